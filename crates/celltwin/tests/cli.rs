//! The `celltwin` binary on bad sharding input: exit status 2 and a message naming what is
//! wrong, before any cell is prepared; `celltwin render --at`, refused out of range and
//! capturing what the conveyor brought in.

use std::process::Command;

fn celltwin(args: &[&str], env: &[(&str, &str)]) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_celltwin"));
    cmd.args(args).env("CELLTWIN_NO_CACHE", "1");
    for var in ["JOB_COMPLETION_INDEX", "CELLTWIN_SHARDS", "SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_MIN", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_STEP"] {
        cmd.env_remove(var);
    }
    cmd.envs(env.iter().copied());
    let out = cmd.output().expect("celltwin runs");
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn check(args: &[&str], env: &[(&str, &str)], expected: &str) {
    let (code, stderr) = celltwin(args, env);
    assert_eq!(code, 2, "{args:?} {env:?}: {stderr}");
    assert!(stderr.contains(expected), "{args:?} {env:?}: expected {expected:?} in {stderr:?}");
    assert!(!stderr.contains("preparing"), "refused before preparing: {stderr}");
}

#[test]
fn bad_shards_exit_2_naming_the_variable() {
    let out = std::env::temp_dir().join(format!("celltwin-cli-{}", std::process::id()));
    let out = out.to_string_lossy().into_owned();
    let run = ["run", "worlds/kr16_stereo.toml", "--episodes", "2", "--no-record", "--out", out.as_str()];
    check(&run, &[("JOB_COMPLETION_INDEX", "1")], "celltwin: JOB_COMPLETION_INDEX=1 is set (a Kubernetes Indexed Job) but not the number of shards");
    check(&run, &[("JOB_COMPLETION_INDEX", "3"), ("CELLTWIN_SHARDS", "3")], "JOB_COMPLETION_INDEX=3 with CELLTWIN_SHARDS=3: shard index 3 is out of range for 3 shard(s)");
    check(&run, &[("SLURM_ARRAY_TASK_ID", "4"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_COUNT", "three")], "SLURM_ARRAY_TASK_COUNT=\"three\": not a non-negative integer");
    check(&[&run[..], &["--shard", "2/2"]].concat(), &[], "invalid value '2/2' for '--shard <I/N>': shard index 2 is out of range for 2 shard(s)");
    check(&["run", "worlds/kr16_stereo.toml", "--out", out.as_str(), "--shard", "0/2", "--rrd", "x.rrd"], &[], "--rrd: a shard writes its recording into its shard directory");
    check(&["merge", "/nonexistent/batch"], &[], "celltwin: /nonexistent/batch: not a directory");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn absurd_thread_counts_are_refused_before_any_work() {
    let out = std::env::temp_dir().join(format!("celltwin-cli-threads-{}", std::process::id()));
    let out = out.to_string_lossy().into_owned();
    check(&["run", "--threads", "100000", "--no-record", "--out", out.as_str()], &[], "--threads 100000: at most 256");
    check(&["run", "--threads", "0", "--no-record", "--out", out.as_str()], &[], "--threads must be at least 1");
    check(&["vision", "export", "--out", out.as_str(), "--threads", "0"], &[], "--threads must be at least 1");
}

#[test]
fn render_at_a_capture_time_outside_its_range_is_refused() {
    let out = std::env::temp_dir().join(format!("celltwin-cli-render-at-{}", std::process::id()));
    let out = out.to_string_lossy().into_owned();
    for (at, expected) in [("-1", "from 0 to 600"), ("NaN", "from 0 to 600"), ("inf", "from 0 to 600"), ("601", "from 0 to 600"), ("soon", "\"soon\" is not a number of seconds")] {
        check(&["render", "worlds/meka_conveyor.toml", "--out", out.as_str(), &format!("--at={at}")], &[], expected);
    }
    // A time the settling has passed (the bin's heap settles after about 1.7 s).
    check(&["render", "worlds/bin_picking.toml", "--out", out.as_str(), "--at", "0.01"], &[], "--at 0.01 s: the world has settled only at");
    let written = std::fs::read_dir(&out).map(|d| d.count()).unwrap_or(0);
    assert_eq!(written, 0, "nothing is rendered");
    let _ = std::fs::remove_dir_all(&out);
}

/// The parts of a rendered camera JSON that the sensor sees (ground truth: this is a test).
fn parts_in_view(camera_json: &std::path::Path) -> usize {
    let info: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(camera_json).expect("camera json")).expect("json");
    info["instances"].as_array().expect("instances").iter().filter(|i| i["class"]["class"] == "part" && i["visible_pixels"].as_u64().unwrap_or(0) > 0).count()
}

#[test]
fn render_at_a_later_time_shows_what_the_conveyor_brought_in() {
    let base = std::env::temp_dir().join(format!("celltwin-cli-render-meka-{}", std::process::id()));
    let (first, later) = (base.join("first"), base.join("later"));
    for (dir, at) in [(&first, None), (&later, Some("20"))] {
        let mut args = vec!["render", "worlds/meka_conveyor.toml", "--out", dir.to_str().expect("utf-8")];
        if let Some(at) = at {
            args.extend(["--at", at]);
        }
        let run = Command::new(env!("CARGO_BIN_EXE_celltwin")).args(&args).output().expect("celltwin runs");
        assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    }
    // Captured as soon as it settles, the belt is empty; 20 s later it carries objects in view.
    assert_eq!(parts_in_view(&first.join("sr4000_camera.json")), 0);
    assert!(parts_in_view(&later.join("sr4000_camera.json")) >= 1, "no object in view at 20 s");
    let _ = std::fs::remove_dir_all(&base);
}

#[test]
fn experiment_scales_are_percent_and_a_fraction_or_100_is_refused_before_any_work() {
    let out = std::env::temp_dir().join(format!("celltwin-cli-scales-{}", std::process::id()));
    let out = out.to_string_lossy().into_owned();
    for bad in ["100", "10,0.3", "-5"] {
        check(&["experiment", "kr16-recognition", "--quick", "--out", out.as_str(), &format!("--scales={bad}")], &[], "each is the percent the camera moves closer, 1 to 89");
    }
    assert!(!std::path::Path::new(&out).exists(), "nothing written");
}

#[test]
fn the_version_names_the_commit_and_help_gives_every_cell_and_command() {
    let out = Command::new(env!("CARGO_BIN_EXE_celltwin")).arg("--version").output().expect("runs");
    let version = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success());
    assert!(version.starts_with(&format!("celltwin {} (commit ", env!("CARGO_PKG_VERSION"))), "{version}");
    let out = Command::new(env!("CARGO_BIN_EXE_celltwin")).arg("help").output().expect("runs");
    let help = String::from_utf8_lossy(&out.stdout).into_owned();
    assert!(out.status.success(), "{help}");
    for cell in ["kr16_stereo", "bin_picking", "meka_conveyor"] {
        assert!(help.contains(cell), "{cell} missing from {help}");
    }
    // Every subcommand clap knows is in the overview.
    let listed: Vec<&str> = help.lines().skip_while(|l| !l.starts_with("Commands:")).skip(1).take_while(|l| l.starts_with("  ")).filter_map(|l| l.split_whitespace().next()).filter(|c| *c != "help").collect();
    assert!(listed.len() >= 11, "{listed:?}");
    // A usage error prints the usage `--help` shows, not one made of what was given.
    let (code, stderr) = celltwin(&["run", "worlds/kr16_stereo.toml", "--bogus"], &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("Usage: celltwin run [OPTIONS] [WORLD]"), "{stderr}");
    let overview = help.split("What each command does").nth(1).expect("overview");
    for c in listed {
        assert!(overview.lines().any(|l| l.trim_start().starts_with(c)), "{c} is not in the overview: {overview}");
    }
}

#[test]
fn a_hand_eye_calibration_that_cannot_meet_its_bounds_refuses_to_run() {
    let dir = std::env::temp_dir().join(format!("celltwin-cli-{}-calibration", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    // A bound no marker locator reaches, and few poses to try.
    let pipeline = dir.join("tight.toml");
    std::fs::write(&pipeline, "name = \"tight\"\ncell = \"kr16_stereo\"\n[calibration]\nmax_poses = 20\nmax_rms_m = 1e-6\n").expect("write");
    let out = dir.join("out");
    let (code, stderr) = celltwin(&["run", "--pipeline", pipeline.to_str().expect("utf-8"), "--episodes", "1", "--no-record", "--out", out.to_str().expect("utf-8")], &[]);
    assert_eq!(code, 2, "{stderr}");
    assert!(stderr.contains("hand-eye: 20 poses did not reach the calibration bounds"), "{stderr}");
    assert!(stderr.contains("RMS residual") && stderr.contains("bound 0.00 mm"), "names the bound missed: {stderr}");
    assert!(!out.join("episodes.jsonl").exists(), "no episode ran");
    // The study's seeds are checked before any work.
    for (seed, expected) in [("9-3", "FIRST <= LAST"), ("x", "not a seed"), ("1-100000", "fewer than 10000"), ("5,3-6", "seed 5 is given twice")] {
        let (code, stderr) = celltwin(&["experiment", "kr16-calibration", "--seed", seed, "--out", out.to_str().expect("utf-8")], &[]);
        assert_eq!(code, 2, "{seed}: {stderr}");
        assert!(stderr.contains(expected) && !stderr.contains("preparing"), "{seed}: {stderr}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
