//! Benchmark of the weather sOC on 5 years of hourly Jokioinen data (Finnish Meteorological
//! Institute, CC BY 4.0), read by the production reader with `examples/soc/weather_jokioinen.toml`:
//! the whole sOC (16-model ARIMA grid included), the chosen pressure ARIMA alone and a VAR(4)
//! alone, each against statsmodels/scipy on the same series in the same run
//! (tests/python/bench_weather.py, with OPCYCLE_PYTHON, default python3).
//! Run: cargo run --release --example bench_weather

use std::path::{Path, PathBuf};
use std::time::Instant;

use opcycle::estimate::weather::run::{WeatherStageConfig, fit_record, read_hourly};
use opcycle::models::arima::fit_arima;
use opcycle::models::season::{Season, finite_runs};
use opcycle::models::var::fit_var;

#[derive(serde::Deserialize)]
struct Pipeline {
    estimate: Estimate,
}

#[derive(serde::Deserialize)]
struct Estimate {
    weather: WeatherStageConfig,
}

fn main() {
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    let input = opcycle::io::data::data_dir().join("weather/fmi_jokioinen/FMI_jokioinen.csv");
    let toml_text = std::fs::read_to_string(root.join("examples/soc/weather_jokioinen.toml")).expect("pipeline");
    let cfg = toml::from_str::<Pipeline>(&toml_text).expect("pipeline TOML").estimate.weather;
    cfg.validate().expect("valid pipeline");
    let rec = read_hourly(&input, &cfg).unwrap_or_else(|e| panic!("{e}"));
    let n = rec.t_s.len();

    let t = Instant::now();
    let file = fit_record(Path::new(&input), &rec, &cfg).expect("weather sOC");
    let t_soc = t.elapsed().as_secs_f64();
    let best = &file.soc.pressure.params().expect("pressure").best;
    let (p, d, q) = (best.p, best.d, best.q);
    let t = Instant::now();
    let a = fit_arima(&rec.cols[2], p, d, q).expect("arima");
    let t_arima = t.elapsed().as_secs_f64();
    let (temp, speed) = (&rec.cols[0], &rec.cols[4]);
    let both: Vec<f64> = temp.iter().zip(speed).map(|(a, b)| a + b).collect();
    let r = finite_runs(&both, 0..n, 1).into_iter().max_by_key(|r| r.len()).expect("a finite run");
    let cols = [&speed[r.clone()], &temp[r.clone()]];
    let reps = 20;
    let t = Instant::now();
    for _ in 0..reps {
        std::hint::black_box(fit_var(&cols, 4).expect("var"));
    }
    let t_var = t.elapsed().as_secs_f64() / reps as f64;
    println!("Jokioinen: n = {n} hours; pressure ARIMA({p},{d},{q}) chosen by BIC, loglike {:.3}", a.loglike);
    println!("opcycle:     weather sOC {t_soc:.3} s; ARIMA({p},{d},{q}) {t_arima:.3} s; VAR(4) on {} rows {:.5} s", r.len(), t_var);

    let dir = std::env::temp_dir().join(format!("opcycle_bench_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let off = (cfg.local_utc_offset_h * 3600.0).round() as i64;
    let num = |v: f64| if v.is_finite() { format!("{v}") } else { "nan".into() };
    let mut csv = String::new();
    for (k, &ts) in rec.t_s.iter().enumerate() {
        let th = (ts + off) as f64 / 3600.0;
        let s = Season::from_unix_s(ts, off).index();
        csv += &format!("{th},{s},{},{},{},{}\n", num(rec.cols[0][k]), num(rec.cols[1][k]), num(rec.cols[2][k]), num(rec.cols[3][k]));
    }
    std::fs::write(dir.join("record.csv"), csv).expect("write");
    let var_csv: String = cols[0].iter().zip(cols[1]).map(|(a, b)| format!("{a},{b}\n")).collect();
    std::fs::write(dir.join("var.csv"), var_csv).expect("write");
    let py = std::env::var("OPCYCLE_PYTHON").unwrap_or_else(|_| "python3".into());
    let script = root.join("tests/python/bench_weather.py");
    let m = &cfg.model;
    let args = [p, d, q, m.arima_max_p, m.arima_max_q].map(|v| v.to_string());
    let out = std::process::Command::new(&py).arg(&script).arg(&dir).args(&args).arg(m.wet_threshold_mm.to_string()).output();
    let _ = std::fs::remove_dir_all(&dir);
    match out {
        Ok(o) if o.status.success() => {
            let v: Vec<f64> = String::from_utf8_lossy(&o.stdout).split_whitespace().filter_map(|x| x.parse().ok()).collect();
            if let [soc_py, arima_py, var_py] = v[..] {
                println!("statsmodels: weather sOC {soc_py:.3} s; ARIMA({p},{d},{q}) {arima_py:.3} s; VAR(4) {var_py:.5} s");
                println!(
                    "ratio statsmodels / opcycle: weather sOC {:.1}x, ARIMA {:.1}x, VAR {:.1}x",
                    soc_py / t_soc,
                    arima_py / t_arima,
                    var_py / t_var
                );
            }
        }
        Ok(o) => println!("python timing failed: {}", String::from_utf8_lossy(&o.stderr)),
        Err(e) => println!("python timing not run ({py}): {e}"),
    }
}
