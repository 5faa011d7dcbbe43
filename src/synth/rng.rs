//! Random streams of the synthesis: dOC `i` of a run with seed `S` draws every model from its own
//! stream, seeded from `(S, i, model tag)` only, never from the order in which work is done. So the same
//! seed gives the same dOCs whatever the thread count, and a model that is absent does not shift the
//! draws of the others.
//!
//! Seeding: SplitMix64 (Steele, Lea, Flood 2014; the finaliser of `java.util.SplittableRandom`) mixes the
//! three words into one 64-bit seed for `rand::rngs::StdRng::seed_from_u64` (ChaCha12 in rand 0.10, fixed
//! by `Cargo.lock`).

use rand::SeedableRng;
use rand::rngs::StdRng;

pub use crate::oc::hash::splitmix64;

/// The seed of dOC `index`'s stream for the model `tag`.
pub fn stream_seed(seed: u64, index: u64, tag: Stream) -> u64 {
    splitmix64(splitmix64(splitmix64(seed) ^ index) ^ tag as u64)
}

/// The random stream of dOC `index` for the model `tag`.
pub fn stream(seed: u64, index: u64, tag: Stream) -> StdRng {
    StdRng::seed_from_u64(stream_seed(seed, index, tag))
}

/// One stream per sampled model (values are part of the output's definition: never renumber).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u64)]
pub enum Stream {
    /// Road type chain.
    RoadType = 1,
    /// Speed signs.
    SpeedSigns = 2,
    /// Topography AR(1).
    Topography = 3,
    /// Curves.
    Curviness = 4,
    /// Roughness.
    Roughness = 5,
    /// Ground type chain.
    GroundType = 6,
    /// Stop signs, give way, traffic lights, speed bumps, unclassified stops.
    PointEvents = 7,
    /// Mission stops.
    MissionStops = 8,
    /// Cargo.
    Cargo = 9,
    /// Power take-off.
    Pto = 10,
    /// Season and start date.
    Season = 11,
    /// Temperature.
    Temperature = 12,
    /// Humidity.
    Humidity = 13,
    /// Pressure.
    Pressure = 14,
    /// Precipitation.
    Precipitation = 15,
    /// Wind.
    Wind = 16,
    /// Traffic density.
    Traffic = 17,
    /// The road bootstrap replicate whose road and mission parameters the dOC is drawn from
    /// (`--parameter-uncertainty` with a road bootstrap).
    Parameters = 18,
    /// The weather bootstrap replicate whose weather parameters the dOC is drawn from
    /// (`--parameter-uncertainty` with a weather bootstrap): a stream of its own, so adding or removing
    /// one bootstrap never moves the other's draw.
    WeatherParameters = 19,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn splitmix_reference_values() {
        // First outputs of SplitMix64 seeded with 0 (state advanced by the golden gamma each call):
        // 0xe220a8397b1dcdaf, 0x6e789e6aa1b965f4 (reference implementation by S. Vigna).
        assert_eq!(splitmix64(0), 0xe220_a839_7b1d_cdaf);
        assert_eq!(splitmix64(0x9E37_79B9_7F4A_7C15), 0x6e78_9e6a_a1b9_65f4);
        assert_ne!(stream_seed(1, 0, Stream::RoadType), stream_seed(1, 1, Stream::RoadType));
        assert_ne!(stream_seed(1, 0, Stream::RoadType), stream_seed(1, 0, Stream::SpeedSigns));
        assert_ne!(stream_seed(1, 0, Stream::RoadType), stream_seed(2, 0, Stream::RoadType));
        assert_ne!(stream_seed(1, 0, Stream::Parameters), stream_seed(1, 0, Stream::WeatherParameters));
    }
}
