//! Shared helpers of the integration tests: finding the real tools (OpenVDB, Blender), and
//! comparing grids value by value.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::Command;

use gasvdb::grid::Grid;
use glam::IVec3;

/// True when the interop tools must be there (CI sets GASVDB_REQUIRE_INTEROP=1).
pub fn interop_required() -> bool {
    std::env::var("GASVDB_REQUIRE_INTEROP").is_ok_and(|v| v == "1")
}

/// A real tool an interop test runs against.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tool {
    /// Python 3.11 with `bpy` 5.0.1 (Blender).
    Bpy,
    /// Python 3.11 with `bpy` 4.2.23 (Blender 4.2 LTS, the extension's oldest).
    Bpy42,
    /// Python with `mitsuba` 3.9.1.
    Mitsuba,
    /// Debian's Python with `pyopenvdb` (OpenVDB 10).
    PyOpenVdb,
    /// OpenVDB's `vdb_print`.
    VdbPrint,
    /// OpenVDB's `vdb_tool`.
    VdbToolCommand,
    /// Slurm 22.05 and munge, run as root.
    Slurm,
    /// Python 3.11 with maturin, ziglang and pytest (builds and tests the Python package).
    Wheel,
    /// Python with OpenUSD's `pxr` (`usd-core` from PyPI).
    Usd,
    /// NanoVDB's `nanovdb_validate`, `nanovdb_print` and `nanovdb_convert`.
    NanoVdb,
}

impl Tool {
    /// Where the tool is, or why it cannot be used.
    pub fn find(self) -> Result<PathBuf, String> {
        let venv = std::env::var("HOME")
            .map(|h| format!("{h}/.cache/gasvdb/venv-py311/bin/python"))
            .unwrap_or_default();
        match self {
            Tool::Bpy => python_with("bpy", "GASVDB_BPY_PYTHON", &venv),
            Tool::Bpy42 => {
                let venv42 = std::env::var("HOME")
                    .map(|h| format!("{h}/.cache/gasvdb/venv-bpy42/bin/python"))
                    .unwrap_or_default();
                python_with("bpy", "GASVDB_BPY42_PYTHON", &venv42)
            }
            Tool::Wheel => {
                let wheel_venv = std::env::var("HOME")
                    .map(|h| format!("{h}/.cache/gasvdb/venv-wheel/bin/python"))
                    .unwrap_or_default();
                python_with(
                    "maturin, ziglang, pytest",
                    "GASVDB_WHEEL_PYTHON",
                    &wheel_venv,
                )
            }
            Tool::Mitsuba => python_with("mitsuba", "GASVDB_MITSUBA_PYTHON", &venv),
            Tool::Usd => {
                let usd_venv = std::env::var("HOME")
                    .map(|h| format!("{h}/.cache/gasvdb/venv-usd/bin/python"))
                    .unwrap_or_default();
                python_with("pxr.Usd", "GASVDB_USD_PYTHON", &usd_venv)
            }
            Tool::PyOpenVdb => {
                python_with("pyopenvdb", "GASVDB_PYOPENVDB_PYTHON", "/usr/bin/python3")
            }
            Tool::NanoVdb => {
                for t in ["nanovdb_print", "nanovdb_convert"] {
                    on_path(t).ok_or_else(|| format!("{t} is not on PATH"))?;
                }
                on_path("nanovdb_validate").ok_or_else(|| "nanovdb_validate is not on PATH".into())
            }
            Tool::VdbPrint => on_path("vdb_print").ok_or_else(|| "vdb_print is not on PATH".into()),
            Tool::VdbToolCommand => {
                on_path("vdb_tool").ok_or_else(|| "vdb_tool is not on PATH".into())
            }
            Tool::Slurm => {
                for t in [
                    "slurmctld",
                    "slurmd",
                    "munged",
                    "sbatch",
                    "squeue",
                    "scontrol",
                ] {
                    on_path(t).ok_or_else(|| format!("{t} is not on PATH"))?;
                }
                let uid = Command::new("id")
                    .arg("-u")
                    .output()
                    .map_err(|e| e.to_string())?;
                if String::from_utf8_lossy(&uid.stdout).trim() != "0" {
                    return Err("the single-node cluster runs as root, and this is not root".into());
                }
                on_path("slurmctld").ok_or_else(|| "slurmctld is not on PATH".into())
            }
        }
    }

    /// The tool, for a test the harness started because the tool was found.
    pub fn path(self) -> PathBuf {
        self.find().unwrap_or_else(|why| {
            panic!("{self:?} was found when the tests started, not now: {why}")
        })
    }
}

/// An interop test: its name, the tools it needs and its body.
pub type Interop = (&'static str, &'static [Tool], fn());

/// Runs interop tests with libtest-mimic, so that the summary tells the truth: a test whose
/// tools are missing is listed as *ignored* (its reason printed), not passed; with
/// GASVDB_REQUIRE_INTEROP=1 (as `.ci/run` sets) it fails instead, and so it does when run
/// with `--ignored` or `--include-ignored`.
pub fn interop_main(tests: &[Interop]) -> std::process::ExitCode {
    use libtest_mimic::{Arguments, Failed, Trial};
    let args = Arguments::from_args();
    let required = interop_required();
    let trials = tests
        .iter()
        .map(|&(name, needs, body)| {
            let missing: Vec<String> = needs
                .iter()
                .filter_map(|t| t.find().err().map(|why| format!("{t:?}: {why}")))
                .collect();
            if missing.is_empty() {
                return Trial::test(name, move || {
                    body();
                    Ok(())
                });
            }
            let why = missing.join("; ");
            if !required {
                eprintln!("ignored {name}: {why} (install with .ci/run)");
            }
            Trial::test(name, move || {
                Err(Failed::from(format!(
                    "{why}: the tool is missing (GASVDB_REQUIRE_INTEROP=1 or --ignored asks for it; run .ci/run to install it)"
                )))
            })
            .with_ignored_flag(!required)
        })
        .collect();
    libtest_mimic::run(&args, trials).exit_code()
}

/// A command on PATH.
pub fn on_path(name: &str) -> Option<PathBuf> {
    std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|d| d.join(name))
            .find(|p| p.is_file())
    })
}

/// A Python interpreter that imports `module`: `env_var` if set, else `fallback`.
pub fn python_with(module: &str, env_var: &str, fallback: &str) -> Result<PathBuf, String> {
    let py = std::env::var_os(env_var)
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(fallback));
    let ok = Command::new(&py)
        .args(["-c", &format!("import {module}")])
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        Ok(py)
    } else {
        Err(format!(
            "no Python with {module} ({}; set {env_var})",
            py.display()
        ))
    }
}

/// Debian's Python with pyopenvdb (OpenVDB 10).
pub fn pyopenvdb() -> PathBuf {
    Tool::PyOpenVdb.path()
}

/// Python 3.11 with bpy 5.0.1 (Blender).
pub fn bpy() -> PathBuf {
    Tool::Bpy.path()
}

/// The repository's root.
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh temporary directory for one test.
pub fn temp_dir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gasvdb-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("temp dir");
    d
}

/// Runs a command, panicking with its output if it fails; returns stdout.
pub fn run(cmd: &mut Command) -> String {
    let out = cmd.output().unwrap_or_else(|e| panic!("{cmd:?}: {e}"));
    assert!(
        out.status.success(),
        "{cmd:?} failed: {}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs this build's `gasvdb` binary in `dir` and returns what it did, success or not.
pub fn gasvdb_in(dir: &Path, args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap_or_else(|e| panic!("gasvdb {args:?}: {e}"))
}

/// The standard output of a command that must have succeeded (else its stderr, as a panic).
pub fn ok(o: &std::process::Output) -> String {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The gas of `loaded` baked in this process at its own voxel size, every value kept
/// (cutoff 0), with the bake's report.
pub fn bake_in_process(loaded: &gasvdb::preset::LoadedPreset) -> (Grid, gasvdb::BakeReport) {
    let p = &loaded.preset;
    let sampling = p.sampling(None).unwrap();
    let gas = gasvdb::scene::gas_object(p, &sampling).expect("the gas");
    let settings = gasvdb::BakeSettings {
        voxel_size: sampling.voxel_size,
        cutoff: 0.0,
    };
    gasvdb::bake(&gas, &settings, &()).unwrap()
}

/// An active value: a voxel (`min == max`) or a tile (inclusive extent).
pub type Record = (IVec3, IVec3, f32);

/// Every active voxel and tile of a grid, sorted.
pub fn records(grid: &Grid) -> Vec<Record> {
    let mut out = Vec::new();
    grid.tree
        .visit_leaves(&mut |l| l.for_each_active(|ijk, v| out.push((ijk, ijk, v))));
    grid.tree
        .visit_active_tiles(&mut |o, log2, v| out.push((o, o + IVec3::splat((1 << log2) - 1), v)));
    sort(&mut out);
    out
}

/// Sorts records by position.
pub fn sort(r: &mut [Record]) {
    r.sort_by_key(|(a, b, _)| (a.x, a.y, a.z, b.x, b.y, b.z));
}

/// Reads a dump written by `tools/openvdb/pyvdb.py dump`: per grid name, its records.
pub fn read_dump(path: &Path) -> Vec<(String, Vec<Record>)> {
    let bytes = std::fs::read(path).expect("dump");
    let mut at = 0usize;
    let mut grids = Vec::new();
    while at < bytes.len() {
        let mut take = |n: usize| {
            let s = &bytes[at..at + n];
            at += n;
            s
        };
        let header = take(4);
        let len = u32::from_le_bytes(header.try_into().unwrap()) as usize;
        let name = String::from_utf8(take(len).to_vec()).unwrap();
        let count = u64::from_le_bytes(take(8).try_into().unwrap()) as usize;
        let mut recs = Vec::with_capacity(count);
        for _ in 0..count {
            let r = take(28);
            let i = |k: usize| i32::from_le_bytes(r[4 * k..4 * k + 4].try_into().unwrap());
            let v = f32::from_le_bytes(r[24..28].try_into().unwrap());
            recs.push((
                IVec3::new(i(0), i(1), i(2)),
                IVec3::new(i(3), i(4), i(5)),
                v,
            ));
        }
        sort(&mut recs);
        grids.push((name, recs));
    }
    grids
}

/// Asserts two record lists are equal, reporting the first difference.
pub fn assert_same(what: &str, ours: &[Record], theirs: &[Record]) {
    assert_eq!(
        ours.len(),
        theirs.len(),
        "{what}: {} active values here, {} there",
        ours.len(),
        theirs.len()
    );
    for (a, b) in ours.iter().zip(theirs) {
        assert!(
            a.0 == b.0 && a.1 == b.1 && a.2.to_bits() == b.2.to_bits(),
            "{what}: first difference {a:?} vs {b:?}"
        );
    }
}

use gasvdb::grid::Transform;
use gasvdb::pipeline::{self, BakeOptions};
use gasvdb::preset;
use gasvdb::vdb::{MetaValue, Metadata, Storage, VdbGrid};
use glam::DVec3;

/// A real baked density grid: `preset_name` at `resolution` voxels along its longest axis.
pub fn baked(preset_name: &str, resolution: u32, storage: Storage) -> VdbGrid {
    let loaded = preset::load_with(
        preset_name,
        &[preset::Override::new(
            "grid.resolution",
            resolution.to_string(),
            "test",
        )],
    )
    .expect("embedded preset");
    let options = BakeOptions {
        storage,
        ..BakeOptions::default()
    };
    pipeline::bake_preset(&loaded, &options, &())
        .expect("bake")
        .density
}

/// A real shadow table of `density` for the preset's first light, as a grid (its first
/// lattice's, for a point light's cube).
pub fn shadow_of(preset_name: &str, density: &VdbGrid, resolution: u32) -> VdbGrid {
    use gasvdb::GridField;
    use gasvdb::shadow::{ShadowSource, ShadowTable, TableBuild};
    let loaded = preset::load(preset_name).expect("embedded preset");
    let light = gasvdb::scene::light(&loaded.preset.lights[0]);
    let table = ShadowTable::build(
        &GridField::new(&density.grid),
        &light,
        &TableBuild::fixed(resolution, ShadowSource::Grid),
    );
    gasvdb::schema::shadow_grids(&table, density.storage, None).remove(0)
}

/// A grid with every structure the format has: leaves at negative coordinates, inactive
/// values that need selection codes 1–6, tiles at all three levels (active and inactive),
/// several root children, and a non-uniform, translated transform.
pub fn feature_grid(storage: Storage) -> VdbGrid {
    let mut grid = Grid::new(Transform::scale_translate(
        DVec3::new(0.1, 0.2, 0.05),
        DVec3::new(1.0, -2.0, 3.0),
    ));
    let t = &mut grid.tree;
    for i in 0..40 {
        t.set(
            IVec3::new(i * 3 - 60, (i * 7) % 23 - 5, i - 20),
            0.25 + i as f32 * 0.015625,
        );
    }
    // Inactive non-background values in single leaves: codes 1 (-bg = -0 is bg here), 2, 4, 5, 6.
    t.set(IVec3::new(100, 100, 100), 1.0);
    t.set_with_state(IVec3::new(100, 100, 101), 0.5, false);
    t.set(IVec3::new(200, 100, 100), 1.0);
    t.set_with_state(IVec3::new(200, 100, 101), 0.5, false);
    t.set_with_state(IVec3::new(200, 100, 102), 0.75, false);
    t.set(IVec3::new(300, 100, 100), 1.0);
    for k in 1..5 {
        t.set_with_state(IVec3::new(300, 100, 100 + k), k as f32, false);
    }
    // Tiles: 8³ and 128³ active, an inactive 8³ tile with a non-background value, a root tile.
    t.set_tile(IVec3::new(8, 8, 8), 3, 0.5, true);
    t.set_tile(IVec3::new(128, 0, 0), 7, 0.375, true);
    t.set_tile(IVec3::new(16, 8, 8), 3, 0.125, false);
    t.set_tile(IVec3::new(-8192, 0, 0), 12, 2.0, true);
    // Far-away root children, in both signs.
    t.set(IVec3::new(5000, -5000, 9000), 3.0);
    t.set(IVec3::new(-5000, 5000, -9000), 4.0);
    let mut metadata = Metadata::new();
    metadata.insert("class", MetaValue::String("fog volume".into()));
    metadata.insert("note", MetaValue::String("every structure".into()));
    VdbGrid {
        name: "features".into(),
        metadata,
        grid,
        storage,
    }
}

/// Density `rho` in the box [0, 1]³ exactly, 0 outside: a closed-form test medium.
pub struct UnitBox(pub f32);

impl gasvdb::vdf::Vdf for UnitBox {
    fn density(&self, _pnt: glam::Vec3, w: glam::Vec3) -> f32 {
        if w.cmpge(glam::Vec3::ZERO).all() && w.cmple(glam::Vec3::ONE).all() {
            self.0
        } else {
            0.0
        }
    }
    fn support(&self) -> gasvdb::Aabb {
        gasvdb::Aabb::new(glam::Vec3::ZERO, glam::Vec3::ONE)
    }
}

/// The mean of an image's colour channels.
pub fn image_mean(i: &gasvdb::render::Image) -> f64 {
    let s: f64 = i.rgba.iter().map(|p| f64::from(p[0] + p[1] + p[2])).sum();
    s / (3 * i.rgba.len()) as f64
}

/// Silhouettes of two renders (alpha > 0.5): pixels `a` covers, pixels where they differ,
/// and differing pixels farther than one pixel from an edge of `a`'s mask.
pub fn silhouettes(a: &gasvdb::render::Image, b: &gasvdb::render::Image) -> (usize, usize, usize) {
    let mask =
        |im: &gasvdb::render::Image| im.rgba.iter().map(|p| p[3] > 0.5).collect::<Vec<bool>>();
    let (ma, mb) = (mask(a), mask(b));
    let (w, h) = (a.width as i64, a.height as i64);
    let at = |x: i64, y: i64| ma[(y.clamp(0, h - 1) * w + x.clamp(0, w - 1)) as usize];
    let (mut differ, mut off) = (0, 0);
    for y in 0..h {
        for x in 0..w {
            let i = (y * w + x) as usize;
            if ma[i] == mb[i] {
                continue;
            }
            differ += 1;
            if !(-1..=1).any(|dy| (-1..=1).any(|dx| at(x + dx, y + dy) != ma[i])) {
                off += 1;
            }
        }
    }
    (ma.iter().filter(|m| **m).count(), differ, off)
}

/// The first code block of the README or of a page of `docs/` whose text starts with
/// `first` (a line, or more), as a user copies it: a fenced block's lines, or an indented block de-indented.
#[allow(dead_code)]
pub fn readme_block(first: &str) -> String {
    let mut files = vec![root().join("README.md")];
    files.extend(doc_pages());
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for block in code_blocks(&text) {
            if block.starts_with(first) {
                return block;
            }
        }
    }
    panic!("no block starting `{first}` in the README or docs/");
}

/// The pages of `docs/` (`*.md`), sorted.
pub fn doc_pages() -> Vec<PathBuf> {
    let mut pages: Vec<PathBuf> = std::fs::read_dir(root().join("docs"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    pages.sort();
    pages
}

/// The code blocks of a Markdown text: fenced (```) and indented (four spaces after a
/// blank line), each as its lines joined, ending in a newline.
pub fn code_blocks(text: &str) -> Vec<String> {
    let lines: Vec<&str> = text.lines().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        if lines[i].trim_start().starts_with("```") {
            let start = i + 1;
            i = start;
            while i < lines.len() && !lines[i].trim_start().starts_with("```") {
                i += 1;
            }
            out.push(
                lines[start..i.min(lines.len())]
                    .join("\n")
                    .trim_end()
                    .to_string()
                    + "\n",
            );
            i += 1;
        } else if lines[i].starts_with("    ") && (i == 0 || lines[i - 1].trim().is_empty()) {
            let start = i;
            while i < lines.len() && (lines[i].starts_with("    ") || lines[i].is_empty()) {
                i += 1;
            }
            let block: Vec<&str> = lines[start..i]
                .iter()
                .map(|l| l.strip_prefix("    ").unwrap_or(l))
                .collect();
            out.push(block.join("\n").trim_end().to_string() + "\n");
        } else {
            i += 1;
        }
    }
    out
}

/// A fresh temporary directory removed when the test that made it ends well (kept, for a
/// look, when it panics): `Deref`s to its path.
pub struct Scratch(PathBuf);

impl Scratch {
    /// `gasvdb-PREFIX-NAME-PID` in the temporary directory, made empty.
    pub fn new(prefix: &str, name: &str) -> Self {
        let d = std::env::temp_dir().join(format!("gasvdb-{prefix}-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).expect("temp dir");
        Scratch(d)
    }
}

impl std::ops::Deref for Scratch {
    type Target = PathBuf;
    fn deref(&self) -> &PathBuf {
        &self.0
    }
}

impl AsRef<Path> for Scratch {
    fn as_ref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// Waits for `child` at most `limit`: its status, or `None` after killing it when it ran
/// past (these are hang guards, not timings).
pub fn wait_limited(
    child: &mut std::process::Child,
    limit: std::time::Duration,
) -> Option<std::process::ExitStatus> {
    let start = std::time::Instant::now();
    loop {
        if let Some(s) = child.try_wait().expect("the child's status") {
            return Some(s);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
}

/// A command as a newcomer's shell runs it: HOME an empty folder of its own, PATH the plain
/// system one with rustup's `CARGO_HOME/bin` first, as rustup's installer sets it (rustup
/// and cargo keep their real homes, as a user who installed Rust has them), none of the
/// tests' GASVDB_* variables, and Debian's Python without `ensurepip` (python3-venv not
/// installed: GASVDB_VENV_WITHOUT_ENSUREPIP=1, which tools/python/make_venv.sh honours), in
/// the repository's folder. Only the build caches are the real ones (XDG_CACHE_HOME, where
/// cargo-zigbuild keeps the linker wrappers whose paths are in the wheel build's flags): with
/// a cache of their own every such test would rebuild the wheel from scratch, to the same
/// result.
pub fn in_fresh_home(home: &Path, script: &str) -> Command {
    let real_home = std::env::var("HOME").unwrap_or_default();
    let cargo_home = std::env::var("CARGO_HOME").unwrap_or(format!("{real_home}/.cargo"));
    let path = format!("{cargo_home}/bin:/usr/local/bin:/usr/bin:/bin");
    let mut c = Command::new("bash");
    c.args(["-euo", "pipefail", "-c", script])
        .current_dir(root())
        .env("HOME", home)
        .env("PATH", path)
        .env(
            "RUSTUP_HOME",
            std::env::var("RUSTUP_HOME").unwrap_or(format!("{real_home}/.rustup")),
        )
        .env("CARGO_HOME", &cargo_home)
        .env(
            "XDG_CACHE_HOME",
            std::env::var("XDG_CACHE_HOME").unwrap_or(format!("{real_home}/.cache")),
        )
        .env("GASVDB_VENV_WITHOUT_ENSUREPIP", "1");
    for (k, _) in std::env::vars_os() {
        if k.to_string_lossy().starts_with("GASVDB") && k != "GASVDB_VENV_WITHOUT_ENSUREPIP" {
            c.env_remove(k);
        }
    }
    c
}

/// The top-level entries of the repository's folder (to tell that a test wrote none).
pub fn root_entries() -> std::collections::BTreeSet<String> {
    std::fs::read_dir(root())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect()
}

/// Runs gasvdb with `args` in `dir` under an address-space limit of `memory` bytes
/// (`prlimit`, where it exists), killed by a watchdog after `watchdog` (a hang guard, not a
/// timing); panics when it hangs.
pub fn gasvdb_limited(
    dir: &Path,
    args: &[&str],
    memory: u64,
    watchdog: std::time::Duration,
) -> std::process::Output {
    use std::process::Stdio;
    let bin = env!("CARGO_BIN_EXE_gasvdb");
    let mut cmd = if Path::new("/usr/bin/prlimit").exists() {
        let mut c = Command::new("/usr/bin/prlimit");
        c.arg(format!("--as={memory}")).arg(bin);
        c
    } else {
        Command::new(bin)
    };
    let mut child = cmd
        .args(args)
        .current_dir(dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("gasvdb runs");
    let status = wait_limited(&mut child, watchdog);
    let output = child.wait_with_output().expect("gasvdb's output");
    assert!(status.is_some(), "gasvdb {args:?} hung past the watchdog");
    output
}
