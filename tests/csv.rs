//! CSV logs at the process boundary: a wide export of a CAN session analyses like the
//! session itself, and a CSV with bad rows exits 3 naming them.

mod common;
use common::{export_wide_csv, repo, shocklog, stderr, stdout, temp_dir, zetas};

#[test]
fn a_wide_csv_export_analyses_like_the_can_log() {
    let dir = temp_dir("csv", "wide");
    let csv = dir.join("autocross-wide.csv");
    let header = export_wide_csv(&csv);
    assert!(
        header.starts_with("time_s,SHOCK_POTS.pot_fl [mm],"),
        "{}",
        &header[..80]
    );

    let out = dir.join("reports");
    for log in [csv.clone(), repo("logs/autocross.log")] {
        let output = shocklog(&[
            "analyse",
            log.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        assert!(output.status.success(), "{}", stderr(&output));
    }
    let from_csv = zetas(&out.join("autocross-wide/summary.json"));
    let from_log = zetas(&out.join("autocross/summary.json"));
    assert_eq!(from_csv.len(), from_log.len());
    assert!(from_csv.len() >= 28, "7 conditions x 2 axles x 2 modes x 2");
    for ((name, csv_zeta), (log_name, log_zeta)) in from_csv.iter().zip(&from_log) {
        assert_eq!(name, log_name);
        assert!(
            (csv_zeta - log_zeta).abs() <= 0.03 * log_zeta,
            "{name}: CSV {csv_zeta} against log {log_zeta}"
        );
    }
    // The paper car's front heave compression in the log, for scale (0.57 here).
    assert!(
        from_log[0].1 > 0.4 && from_log[0].1 < 0.8,
        "{:?}",
        from_log[0]
    );
}

#[test]
fn a_csv_with_bad_rows_exits_3_naming_the_lines() {
    let dir = temp_dir("csv", "bad");
    let path = dir.join("bad.csv");
    std::fs::write(
        &path,
        "time;pot_fl [mm];pot_fr [mm]\n\
         0,000;25,0;24,0\n\
         0,002;25,5\n\
         0,004;oops;24,5\n\
         zero;1;2\n\
         0,006;26,0;25,0\n",
    )
    .unwrap();
    let output = shocklog(&["inspect", path.to_str().unwrap()]);
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let warning = stderr(&output);
    assert!(
        warning.contains("1 of 6 lines") && warning.contains("line 5: time `zero`"),
        "{warning}"
    );
    assert!(
        warning.contains("line 3: 2 fields, the header has 3"),
        "{warning}"
    );
    assert!(
        warning.contains("line 4: column `pot_fl`: `oops`"),
        "{warning}"
    );
    let text = stdout(&output);
    assert!(text.contains("delimiter `;` with decimal commas"), "{text}");
    assert!(text.contains("pot_fl"), "{text}");

    // The same file read with the wrong delimiter given: one column, no time.
    let output = shocklog(&["inspect", path.to_str().unwrap(), "--delimiter", ","]);
    assert_eq!(output.status.code(), Some(1), "{}", stderr(&output));

    // Export reads CSV without a DBC; unknown signals are named with the known ones.
    let out = dir.join("long.csv");
    let export = |signals: &str| {
        shocklog(&[
            "export",
            path.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
            "--signals",
            signals,
        ])
    };
    let output = export("pot_fl");
    assert_eq!(output.status.code(), Some(3), "{}", stderr(&output));
    let long = std::fs::read_to_string(&out).unwrap();
    assert_eq!(
        long.lines().collect::<Vec<_>>(),
        vec![
            "time_s,signal,value",
            "0.000000,pot_fl,25.0",
            "0.002000,pot_fl,25.5",
            "0.006000,pot_fl,26.0"
        ]
    );
    let output = export("pot_f");
    assert_eq!(output.status.code(), Some(1));
    assert!(
        stderr(&output).contains("pot_fl, pot_fr"),
        "{}",
        stderr(&output)
    );
}

#[test]
fn csv_flags_parse_and_bad_delimiters_are_usage_errors() {
    let output = shocklog(&["inspect", "x.csv", "--delimiter", "ab"]);
    assert_eq!(output.status.code(), Some(2));
    assert!(stderr(&output).contains("one ASCII character"));
    let dir = temp_dir("csv", "flags");
    let path = dir.join("tabs.txt");
    std::fs::write(&path, "t_ms\tstamp\tv\n0\t5\t1\n1\t4\t2\n").unwrap();
    let output = shocklog(&[
        "inspect",
        path.to_str().unwrap(),
        "--delimiter",
        "tab",
        "--time-column",
        "STAMP",
        "--json",
    ]);
    // `stamp` decreases: one backwards time, a warning but no loss.
    assert_eq!(output.status.code(), Some(0), "{}", stderr(&output));
    let json: serde_json::Value = serde_json::from_slice(&output.stdout).unwrap();
    assert_eq!(json["stats"]["csv"]["time_column"], "stamp");
    assert_eq!(json["stats"]["csv"]["backwards_times"], 1);
    assert_eq!(json["signals"][1]["signal"], "v");
    assert!(
        stderr(&output).contains("go back in time"),
        "{}",
        stderr(&output)
    );
}
