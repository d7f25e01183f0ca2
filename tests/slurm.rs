//! Sharded bakes and frame ranges on a real Slurm 22.05 cluster: a single node on this
//! machine (`tools/slurm/local_cluster.sh`: munged, slurmctld and slurmd with a generated
//! slurm.conf, state in a temporary folder), the scripts of `tools/slurm/` submitted with
//! `submit.sh`, and their outputs byte for byte the local bakes. The daemons are stopped by
//! pid and the folder removed, pass or fail.
//!
//! Listed as ignored, with the reason printed, when Slurm or munge is not installed or the
//! test does not run as root; failing instead with `GASVDB_REQUIRE_INTEROP=1` (as `.ci/run`
//! sets).

mod common;

use std::path::{Path, PathBuf};

use common::{Tool, interop_main};
use std::process::Command;
use std::time::{Duration, Instant};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The local cluster; stops its daemons when dropped.
struct Cluster {
    dir: PathBuf,
    pids: Vec<u32>,
}

impl Cluster {
    fn start(dir: &Path) -> Result<Cluster, String> {
        let o = Command::new("bash")
            .arg(root().join("tools/slurm/local_cluster.sh"))
            .arg("start")
            .arg(dir)
            .output()
            .map_err(|e| e.to_string())?;
        let mut pids = Vec::new();
        for name in ["munged", "slurmctld", "slurmd"] {
            if let Ok(s) = std::fs::read_to_string(dir.join(format!("{name}.pid"))) {
                pids.extend(s.trim().parse::<u32>().ok());
            }
        }
        let cluster = Cluster {
            dir: dir.to_path_buf(),
            pids,
        };
        if !o.status.success() {
            return Err(format!(
                "the local cluster did not start: {}",
                String::from_utf8_lossy(&o.stderr)
            ));
        }
        Ok(cluster)
    }

    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        let _ = Command::new("bash")
            .arg(root().join("tools/slurm/local_cluster.sh"))
            .arg("stop")
            .arg(&self.dir)
            .status();
        for pid in &self.pids {
            let alive = Command::new("kill")
                .args(["-0", &pid.to_string()])
                .stderr(std::process::Stdio::null())
                .status()
                .is_ok_and(|s| s.success());
            if alive {
                let _ = Command::new("kill").args(["-9", &pid.to_string()]).status();
                eprintln!("daemon {pid} was still running after stop");
            }
        }
    }
}

fn slurm(cluster: &Cluster, tool: &str, args: &[&str]) -> String {
    let o = Command::new(tool)
        .args(args)
        .env("SLURM_CONF", cluster.conf())
        .output()
        .unwrap_or_else(|e| panic!("{tool}: {e}"));
    String::from_utf8_lossy(&o.stdout).to_string()
}

fn same_bytes(a: &Path, b: &Path) -> bool {
    match (std::fs::read(a), std::fs::read(b)) {
        (Ok(x), Ok(y)) => x == y,
        _ => false,
    }
}

fn shards_and_frame_ranges_run_on_a_real_slurm_cluster() {
    // The harness ran this only with Slurm, munge and root (`Tool::Slurm`).
    let base = std::env::temp_dir().join(format!("gasvdb-slurm-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let cluster = match Cluster::start(&base.join("cluster")) {
        Ok(c) => c,
        Err(e) => panic!("the single-node cluster did not start: {e}"),
    };
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    let out = base.join("out");
    let submit = |args: &[&str]| -> Vec<(String, String)> {
        let o = Command::new("bash")
            .arg(root().join("tools/slurm/submit.sh"))
            .args(args)
            .env("SLURM_CONF", cluster.conf())
            .env("GASVDB", bin)
            .output()
            .unwrap();
        assert!(
            o.status.success(),
            "submit.sh {args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        String::from_utf8_lossy(&o.stdout)
            .lines()
            .filter_map(|l| {
                l.split_once(' ')
                    .map(|(a, b)| (a.to_string(), b.trim().to_string()))
            })
            .collect()
    };
    let out_s = out.to_string_lossy().to_string();
    let frames_out = out.join("frames").to_string_lossy().to_string();
    let mut jobs = submit(&["shards", "steam-teacup", &out_s, "3", "64"]);
    jobs.extend(submit(&[
        "frames",
        "smoke-column",
        &frames_out,
        "1-5",
        "2",
        "48",
    ]));
    let names: Vec<&str> = jobs.iter().map(|j| j.0.as_str()).collect();
    assert_eq!(names, ["shards", "merge", "frames"], "{jobs:?}");
    // Wait for every job to leave the queue.
    let ids: Vec<&str> = jobs.iter().map(|j| j.1.as_str()).collect();
    let start = Instant::now();
    loop {
        let q = slurm(
            &cluster,
            "squeue",
            &["-h", "-o", "%i %T", "-j", &ids.join(",")],
        );
        if q.trim().is_empty() {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "jobs still queued after 300 s:\n{q}"
        );
        std::thread::sleep(Duration::from_millis(500));
    }
    eprintln!("the jobs ran in {:.1} s", start.elapsed().as_secs_f64());
    for (name, id) in &jobs {
        let show = slurm(&cluster, "scontrol", &["show", "job", id]);
        let states: Vec<&str> = show
            .split_whitespace()
            .filter_map(|w| w.strip_prefix("JobState="))
            .collect();
        assert!(
            !states.is_empty() && states.iter().all(|s| *s == "COMPLETED"),
            "{name} job {id}: {states:?}\n{show}"
        );
    }
    // The same bakes on this machine, without Slurm.
    let local = base.join("local");
    std::fs::create_dir_all(&local).unwrap();
    let bake = |args: &[&str]| {
        let o = Command::new(bin).args(args).arg("-q").output().unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let whole = local.join("steam.vdb");
    bake(&[
        "bake",
        "steam-teacup",
        "--resolution",
        "64",
        "-o",
        &whole.to_string_lossy(),
    ]);
    assert!(
        same_bytes(&whole, &out.join("steam-teacup.vdb")),
        "merged steam differs"
    );
    assert!(
        same_bytes(
            &local.join("steam.shadows.vdb"),
            &out.join("steam-teacup.shadows.vdb")
        ),
        "merged steam sidecar differs"
    );
    assert!(
        !out.join("parts/steam-teacup.part1.vdb").exists(),
        "the merge job left its parts"
    );
    let pattern = local.join("smoke.####.vdb");
    bake(&[
        "bake",
        "smoke-column",
        "--resolution",
        "48",
        "--frames",
        "1-5",
        "-o",
        &pattern.to_string_lossy(),
    ]);
    for f in 1..=5 {
        for suffix in ["vdb", "shadows.vdb"] {
            let ours = local.join(format!("smoke.{f:04}.{suffix}"));
            let theirs = out.join(format!("frames/smoke-column.{f:04}.{suffix}"));
            assert!(same_bytes(&ours, &theirs), "frame {f} ({suffix}) differs");
        }
    }
    let pids = cluster.pids.clone();
    assert_eq!(pids.len(), 3, "pids of munged, slurmctld, slurmd: {pids:?}");
    drop(cluster);
    for pid in pids {
        assert!(
            !Path::new(&format!("/proc/{pid}")).exists()
                || std::fs::read_to_string(format!("/proc/{pid}/stat"))
                    .is_ok_and(|s| s.contains(") Z ")),
            "daemon {pid} still runs"
        );
    }
    std::fs::remove_dir_all(&base).ok();
}

fn main() -> std::process::ExitCode {
    interop_main(&[(
        "shards_and_frame_ranges_run_on_a_real_slurm_cluster",
        &[Tool::Slurm],
        shards_and_frame_ranges_run_on_a_real_slurm_cluster,
    )])
}
