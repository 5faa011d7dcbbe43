//! Signals over time and over distance.

use super::Signal;

/// Signals sampled on a regular time base (bin means), for one mission.
///
/// `t_ns[i]` is the bin centre; a value is NaN where the signal had no sample in that bin.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TimeSeries {
    /// Time step, s.
    pub step_s: f64,
    /// Bin centres, nanoseconds since the Unix epoch.
    pub t_ns: Vec<u64>,
    /// Distance from the mission start at each bin, m.
    pub dist_m: Vec<f64>,
    /// Signals, each as long as `t_ns`.
    pub signals: Vec<(Signal, Vec<f64>)>,
}

impl TimeSeries {
    /// The values of `signal`, if present.
    pub fn get(&self, signal: Signal) -> Option<&[f64]> {
        self.signals.iter().find(|(s, _)| *s == signal).map(|(_, v)| v.as_slice())
    }
}

/// One road signal on the distance grid, named by what it is.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum GridSignal {
    /// Vehicle speed, m/s.
    SpeedMps,
    /// Altitude (smoothed), m.
    AltitudeM,
    /// Road grade, % (rise over run x 100).
    GradePct,
    /// Signed curvature, 1/m (positive = left turn).
    CurvatureInvM,
    /// Legal speed limit, m/s.
    SpeedLimitMps,
    /// Road type code (see `estimate` road type), dimensionless.
    RoadTypeCode,
    /// Fuel rate, L/h.
    FuelRateLph,
    /// Gross combination weight, kg.
    MassKg,
    /// Ambient temperature, degrees Celsius.
    AmbientTempC,
    /// Barometric pressure, kPa.
    PressureKpa,
    /// Latitude, degrees WGS84.
    LatitudeDeg,
    /// Longitude, degrees WGS84.
    LongitudeDeg,
}

impl GridSignal {
    /// Every grid signal in output order.
    pub const ALL: [GridSignal; 12] = [
        GridSignal::SpeedMps,
        GridSignal::AltitudeM,
        GridSignal::GradePct,
        GridSignal::CurvatureInvM,
        GridSignal::SpeedLimitMps,
        GridSignal::RoadTypeCode,
        GridSignal::FuelRateLph,
        GridSignal::MassKg,
        GridSignal::AmbientTempC,
        GridSignal::PressureKpa,
        GridSignal::LatitudeDeg,
        GridSignal::LongitudeDeg,
    ];

    /// Stable snake_case name with unit.
    pub fn name(self) -> &'static str {
        match self {
            GridSignal::SpeedMps => "speed_mps",
            GridSignal::AltitudeM => "altitude_m",
            GridSignal::GradePct => "grade_pct",
            GridSignal::CurvatureInvM => "curvature_1pm",
            GridSignal::SpeedLimitMps => "speed_limit_mps",
            GridSignal::RoadTypeCode => "road_type_code",
            GridSignal::FuelRateLph => "fuel_rate_lph",
            GridSignal::MassKg => "mass_kg",
            GridSignal::AmbientTempC => "ambient_temp_c",
            GridSignal::PressureKpa => "pressure_kpa",
            GridSignal::LatitudeDeg => "latitude_deg",
            GridSignal::LongitudeDeg => "longitude_deg",
        }
    }

    /// Inverse of [`GridSignal::name`].
    pub fn from_name(name: &str) -> Option<GridSignal> {
        GridSignal::ALL.iter().copied().find(|s| s.name() == name)
    }
}

/// Road signals on a regular distance grid `s_i = i * spacing_m`, i = 0..len.
///
/// The grid is the dOC's road part (thesis Table 2.2). A value is NaN where it is unknown
/// (e.g. grade inside a long GNSS outage). Linear-interpolated quantities (altitude, curvature)
/// and piecewise-constant ones (speed limit, road type) share the grid; the interpolation model
/// of each is that of Table 2.2.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DistanceGrid {
    /// Grid spacing L_s, m (the AR(1) topography model's phi depends on it: notes section 6).
    pub spacing_m: f64,
    /// Time at which the vehicle passed each grid point, nanoseconds since the Unix epoch.
    pub t_ns: Vec<u64>,
    /// Signals, each as long as `t_ns`.
    pub signals: Vec<(GridSignal, Vec<f64>)>,
}

impl DistanceGrid {
    /// Number of grid points.
    pub fn len(&self) -> usize {
        self.t_ns.len()
    }

    /// True when the grid has no points.
    pub fn is_empty(&self) -> bool {
        self.t_ns.is_empty()
    }

    /// Distance of grid point `i`, m.
    pub fn dist_m(&self, i: usize) -> f64 {
        i as f64 * self.spacing_m
    }

    /// The values of `signal`, if present.
    pub fn get(&self, signal: GridSignal) -> Option<&[f64]> {
        self.signals.iter().find(|(s, _)| *s == signal).map(|(_, v)| v.as_slice())
    }
}

/// What a dOC carries beyond the grid and time tables (a synthetic dOC's weather, traffic and PTO):
/// the series over time by topic, and the traffic model that turns its density series into a
/// stream speed.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DocSeries {
    /// Series by topic: (log times in ns, ascending; values).
    pub topics: std::collections::BTreeMap<String, (Vec<u64>, Vec<f64>)>,
    /// The traffic model (None: the dOC carries none, so no traffic can be applied).
    pub traffic: Option<DocTraffic>,
}

impl DocSeries {
    /// The series of `topic`.
    pub fn get(&self, topic: &str) -> Option<&(Vec<u64>, Vec<f64>)> {
        self.topics.get(topic)
    }
}

/// The traffic model a synthetic dOC carries (thesis Sect. 2.3.4): per traffic road type (and posted
/// speed limit, when the traffic sOC has density models per limit), its fundamental diagram and the
/// road-type codes of the grid (`road_type_code`, the road sOC's class indices, eq. 2.21) on which its
/// density series `/traffic/<name>/density_veh_per_km` applies.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct DocTraffic {
    /// The road sOC's road-type class names, in code order (for reading; codes index them).
    pub classes: Vec<String>,
    /// One per traffic road type (and limit) that applies somewhere.
    pub road_types: Vec<DocTrafficRoadType>,
}

/// One traffic road type of [`DocTraffic`].
#[derive(Clone, Debug, PartialEq)]
pub struct DocTrafficRoadType {
    /// Topic segment of its density series (`/traffic/<name>/density_veh_per_km`).
    pub name: String,
    /// The traffic sOC's road type it comes from.
    pub road_type: String,
    /// Fundamental diagram (`greenshields` eq. 2.39, `greenberg`, `underwood`, `triangular`).
    pub diagram: String,
    /// The diagram's parameters by name (units in the names: `free_flow_speed_kmph`, ...).
    pub params: Vec<(String, f64)>,
    /// The posted speed limit its density model belongs to, km/h (None: the road type's model, for
    /// any limit).
    pub speed_limit_kmph: Option<f64>,
    /// Road-type codes (class indices) it applies on.
    pub road_type_codes: Vec<u32>,
}

impl DocTrafficRoadType {
    /// The parameter `name`, if carried.
    pub fn param(&self, name: &str) -> Option<f64> {
        self.params.iter().find(|(n, _)| n == name).map(|p| p.1)
    }
}
