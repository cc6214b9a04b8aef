//! What a user brings: formats, columns, uneven sampling, and every kind of bad input.

use std::path::PathBuf;

use slipmap_classify::{read_signal, Column, ReadOptions, SignalError};

fn file(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slipmap-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

fn rows(n: usize, sep: &str) -> String {
    (0..n).map(|k| format!("{}{sep}{}\n", k as f64 * 0.01, (k as f64 * 0.1).sin())).collect()
}

#[test]
fn csv_tsv_whitespace_json_with_and_without_headers_read_the_same() {
    let want: Vec<f64> = (0..200).map(|k| (k as f64 * 0.1).sin()).collect();
    let cases = [
        ("a.csv", format!("# comment\nt,force\n{}", rows(200, ","))),
        ("b.tsv", format!("time\tF\n{}", rows(200, "\t"))),
        ("c.txt", format!("# only comments above\n{}", rows(200, "   "))),
        ("d.json", format!("{{\"t\": [{}], \"f\": [{}]}}",
            (0..200).map(|k| (k as f64 * 0.01).to_string()).collect::<Vec<_>>().join(","),
            want.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(","))),
    ];
    for (name, text) in cases {
        let l = read_signal(&file(name, &text), &ReadOptions::default()).unwrap();
        assert_eq!(l.signal.len(), 200, "{name}");
        assert!((l.signal.dt - 0.01).abs() < 1e-12, "{name}");
        for (a, b) in l.signal.values.iter().zip(&want) {
            assert!((a - b).abs() < 1e-12, "{name}");
        }
    }
}

#[test]
fn our_signal_csv_defaults_to_t_s_and_f_res_dyn_and_columns_can_be_chosen() {
    let mut text = String::from("t_s,f_res_dyn,f_y_dyn,f_spring_dyn,x_cover_cm,y_cover_cm,vx_cover_cm_s\n");
    for k in 0..100 {
        text += &format!("{},{},{},{},0,0,0\n", k as f64 * 0.1, k, 2 * k, 3 * k);
    }
    let p = file("signal.csv", &text);
    let l = read_signal(&p, &ReadOptions::default()).unwrap();
    assert_eq!(l.signal.values[10], 10.0);
    let by_name = ReadOptions { force_col: Some(Column::Name("f_spring_dyn".into())), ..Default::default() };
    assert_eq!(read_signal(&p, &by_name).unwrap().signal.values[10], 30.0);
    let by_index = ReadOptions { force_col: Some(Column::Index(3)), ..Default::default() };
    assert_eq!(read_signal(&p, &by_index).unwrap().signal.values[10], 20.0);
}

#[test]
fn uneven_sampling_is_resampled_onto_a_uniform_grid() {
    // Times jittered around a 0.01 grid; the force is linear in time, so interpolation is exact.
    let text: String = (0..300)
        .map(|k| {
            let t = k as f64 * 0.01 + if k % 3 == 1 { 0.004 } else { 0.0 };
            format!("{t} {}\n", 2.0 * t + 1.0)
        })
        .collect();
    let l = read_signal(&file("uneven.txt", &text), &ReadOptions::default()).unwrap();
    assert!(l.resampled);
    let s = &l.signal;
    for (k, v) in s.values.iter().enumerate() {
        let t = s.t0 + k as f64 * s.dt;
        assert!((v - (2.0 * t + 1.0)).abs() < 0.02, "sample {k}: {v} at t {t}");
    }
}

#[test]
fn bad_input_gets_a_clear_typed_error() {
    let long_bad = |line: &str| format!("{}{line}\n{}", rows(50, ","), rows(100, ",").lines().skip(60).map(|l| format!("{l}\n")).collect::<String>());
    let cases: Vec<(&str, String, &str)> = vec![
        ("empty.csv", String::new(), "no numeric rows"),
        ("text.csv", "a,b\nc,d\n".into(), "no numeric rows"),
        ("single.csv", (0..100).map(|k| format!("{k}\n")).collect(), "single column"),
        ("nan.csv", long_bad("0.505,nan"), "not finite"),
        ("inf.csv", long_bad("0.505,inf"), "not finite"),
        ("back.csv", long_bad("0.3,1.0"), "earlier than the previous"),
        ("dup.csv", long_bad("0.49,1.0"), "duplicated"),
        ("short.csv", rows(20, ","), "at least 64"),
        ("words.csv", long_bad("0.505,abc"), "not a number"),
        ("json.json", "{\"t\": [1, 2], \"g\": [1, 2]}".into(), "expected {\"t\""),
        ("jlen.json", "{\"t\": [1, 2, 3], \"f\": [1, 2]}".into(), "\"f\" has 2"),
    ];
    for (name, text, needle) in cases {
        let p = file(name, &text);
        let err = read_signal(&p, &ReadOptions::default()).unwrap_err();
        let msg = err.to_string();
        assert!(msg.contains(name), "{name}: {msg}");
        assert!(msg.contains(needle), "{name}: expected {needle:?} in {msg}");
    }
    let p = file("named.csv", &format!("t,f\n{}", rows(100, ",")));
    let missing = ReadOptions { force_col: Some(Column::Name("force".into())), ..Default::default() };
    let err = read_signal(&p, &missing).unwrap_err();
    assert!(matches!(err, SignalError::Column { .. }));
    assert!(err.to_string().contains("available: t, f"), "{err}");
    let err = read_signal(&PathBuf::from("/nonexistent/s.csv"), &ReadOptions::default()).unwrap_err();
    assert!(matches!(err, SignalError::Read { .. }));
}

#[test]
fn nan_forces_are_interpolated_only_when_asked() {
    let mut text = rows(200, ",");
    text = text.replacen("0.5,", "0.5,nan\n#", 1);
    let p = file("gap.csv", &text);
    assert!(read_signal(&p, &ReadOptions::default()).is_err());
    let l = read_signal(&p, &ReadOptions { interpolate_nan: true, ..Default::default() }).unwrap();
    assert_eq!(l.missing_filled, 1);
    assert!(l.signal.values.iter().all(|v| v.is_finite()));
}
