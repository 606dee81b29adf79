//! How a run behaves: errors, threads, Ctrl-C.

use super::*;

#[test]
fn bad_input_is_a_message_and_a_nonzero_exit() {
    let dir = tempfile::tempdir().unwrap();
    let garbage = dir.path().join("bad.vol");
    std::fs::write(&garbage, b"X: 10\nY: 10\nZ: 10\nVersion: 3\n.\nnot zlib").unwrap();
    let cases: Vec<Vec<String>> = vec![
        vec!["surface".into(), "--shape".into(), "blob".into()],
        vec![
            "surface".into(),
            "--shape".into(),
            "sphere".into(),
            "--h".into(),
            "nan".into(),
        ],
        vec![
            "surface".into(),
            "--shape".into(),
            "sphere".into(),
            "--h".into(),
            "1e-7".into(),
        ],
        vec![
            "surface".into(),
            "--vol".into(),
            garbage.display().to_string(),
        ],
        vec!["surface".into(), "--vol".into(), "/nonexistent.vol".into()],
        vec![
            "export".into(),
            "--shape".into(),
            "sphere".into(),
            "--out".into(),
            "x.stl".into(),
        ],
        vec!["surface".into()],
    ];
    for args in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = digilap(&a);
        assert!(!out.status.success(), "{args:?} should fail");
        assert!(out.stdout.is_empty(), "{args:?} printed on stdout");
        assert!(!out.stderr.is_empty(), "{args:?} gave no message");
    }
}

#[test]
fn threads_sizes_the_pool_the_work_runs_in() {
    let run = |threads: &str| {
        json(&[
            "--threads",
            threads,
            "eval",
            "--shape",
            "sphere",
            "--h",
            "0.2",
            "--operator",
            "heat",
            "--function",
            "z",
            "--json",
        ])
    };
    assert_eq!(run("1")["threads"], 1);
    assert_eq!(run("3")["threads"], 3);
    let all = std::thread::available_parallelism().map_or(1, |n| n.get());
    assert_eq!(run("0")["threads"], all);
    // The same operator whatever the thread count (up to the order of parallel sums).
    let (one, three) = (
        run("1")["l2"].as_f64().unwrap(),
        run("3")["l2"].as_f64().unwrap(),
    );
    assert!((one - three).abs() <= 1e-12 * one, "{one} vs {three}");
    let out = digilap(&["--threads", "x", "surface", "--shape", "sphere"]);
    assert!(!out.status.success());
}

#[test]
fn ctrl_c_cancels_a_long_command_cleanly_with_exit_code_130() {
    // 100 eigenpairs of bunny-64 by the heat operator take about 17 s: interrupted 1.5 s in
    // (the default polygonal operator finishes in about 1.5 s, too close to the signal).
    let vol = format!("{}/../../data/bunny-64.vol", env!("CARGO_MANIFEST_DIR"));
    let child = Command::new(env!("CARGO_BIN_EXE_digilap"))
        .args([
            "spectral",
            "--vol",
            &vol,
            "--k",
            "100",
            "--operator",
            "heat",
            "--json",
        ])
        .args([
            "--out",
            std::env::temp_dir()
                .join("digilap-ctrl-c")
                .to_str()
                .unwrap(),
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(1500));
    let sent = std::time::Instant::now();
    let kill = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    let latency = sent.elapsed();
    let stderr = String::from_utf8_lossy(&out.stderr);
    println!(
        "exit {:?} {latency:?} after SIGINT: {stderr}",
        out.status.code()
    );
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted"), "{stderr}");
    assert!(out.stdout.is_empty(), "no JSON for a cancelled command");
    assert!(latency < std::time::Duration::from_secs(2), "{latency:?}");
}
