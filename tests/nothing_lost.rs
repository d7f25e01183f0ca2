//! Nothing lost (issue 42): every grid gasvdb writes carries its digest and is checked
//! wherever the density is (a damaged `temperature` or `color` grid makes `render` warn), the
//! memory estimate counts every grid a bake writes, frame patterns keep their bytes, `--format`
//! and the output's extension agree, and the messages name what is wrong.

mod common;

use std::path::Path;
use std::process::{Command, Output};

use common::temp_dir;
use gasvdb::vdb::{self, MetaValue};

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

fn ok(c: &mut Command) -> Output {
    let o = c.output().unwrap();
    assert!(o.status.success(), "{c:?}: {}", text(&o.stderr));
    o
}

/// Rewrites `path` with one bit flipped in the first non-zero value of grid `name` (a
/// float grid, or a channel of the `color` vectors), its digest left as it was.
fn flip_a_bit(path: &Path, name: &str) {
    let mut file = vdb::read_file(path).unwrap();
    let mut flipped = false;
    for g in &mut file.grids {
        if let Some(f) = g.grid.as_mut().filter(|f| f.name == name) {
            f.grid.tree.visit_leaves_mut(&mut |leaf| {
                if !flipped && let Some(i) = (0..leaf.values.len()).find(|&i| leaf.values[i] > 0.0)
                {
                    leaf.values[i] = f32::from_bits(leaf.values[i].to_bits() ^ 1 << 20);
                    flipped = true;
                }
            });
        }
        if let Some(v) = g.vector.as_mut().filter(|v| v.name == name) {
            v.grid.tree.visit_leaves_mut(&mut |leaf| {
                if !flipped
                    && let Some(i) = (0..leaf.values.len()).find(|&i| leaf.values[i].x > 0.0)
                {
                    leaf.values[i].x = f32::from_bits(leaf.values[i].x.to_bits() ^ 1 << 20);
                    flipped = true;
                }
            });
        }
    }
    assert!(flipped, "{name} has a value to flip");
    let refs: Vec<vdb::GridRef<'_>> = file
        .grids
        .iter()
        .filter_map(|g| match (&g.grid, &g.vector) {
            (Some(f), _) => Some(vdb::GridRef::Float(f)),
            (_, Some(v)) => Some(vdb::GridRef::Vector(v)),
            _ => None,
        })
        .collect();
    vdb::write_file_with(path, &refs, &file.metadata, &Default::default()).unwrap();
}

/// A render of `file` (small, quick): its stderr.
fn render(file: &Path, out: &Path) -> String {
    let o = ok(gasvdb()
        .arg("render")
        .arg(file)
        .args(["--width", "32", "--height", "24", "--spp", "1", "-q", "-o"])
        .arg(out));
    text(&o.stderr)
}

#[test]
fn a_damaged_glow_or_colour_grid_is_said_by_render_info_and_export() {
    let dir = temp_dir("damaged-glow");
    for (preset, grid) in [("fire-column", "temperature"), ("coloured-fog", "color")] {
        let file = dir.join(format!("{preset}.vdb"));
        ok(gasvdb()
            .args([
                "bake",
                preset,
                "--resolution",
                "64",
                "--no-shadows",
                "-q",
                "-o",
            ])
            .arg(&file));
        // Every grid carries its digest, the vectors too.
        let read = vdb::read_file(&file).unwrap();
        for g in &read.grids {
            let metadata = g
                .grid
                .as_ref()
                .map(|f| &f.metadata)
                .or(g.vector.as_ref().map(|v| &v.metadata));
            if let Some(m) = metadata {
                assert!(
                    matches!(
                        m.get(gasvdb::schema::META_DIGEST),
                        Some(MetaValue::String(_))
                    ),
                    "{preset}: grid `{}` has no digest",
                    g.name
                );
            }
        }
        let intact = render(&file, &dir.join("intact.exr"));
        // A frame's `vel` is sealed too.
        let frame = dir.join(format!("{preset}.####.vdb"));
        ok(gasvdb()
            .args([
                "bake",
                preset,
                "--resolution",
                "32",
                "--frames",
                "2-2",
                "--no-shadows",
                "-q",
                "-o",
            ])
            .arg(&frame));
        let read = vdb::read_file(&dir.join(format!("{preset}.0002.vdb"))).unwrap();
        let vel = read
            .grids
            .iter()
            .find_map(|g| g.vector.as_ref().filter(|v| v.name == "vel"));
        assert!(
            vel.is_some_and(|v| v.metadata.get(gasvdb::schema::META_DIGEST).is_some()),
            "{preset}: the frame's vel has no digest"
        );
        assert!(!intact.contains("digest"), "{preset}: {intact}");
        flip_a_bit(&file, grid);
        let said = render(&file, &dir.join("damaged.exr"));
        assert!(
            said.contains(&format!("grid `{grid}` does not match the digest")),
            "{preset}: render says nothing of the damaged {grid}: {said}"
        );
        let info = text(&ok(gasvdb().arg("info").arg(&file)).stderr);
        assert!(
            info.contains("does not match the digest"),
            "{preset}: {info}"
        );
        let nvdb = dir.join(format!("{preset}.nvdb"));
        let export = text(
            &ok(gasvdb()
                .args(["export", "nanovdb"])
                .arg(&file)
                .arg("-o")
                .arg(&nvdb))
            .stderr,
        );
        assert!(
            export.contains("does not match the digest"),
            "{preset}: {export}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// A bake's summary (`bake --json`) of `preset` at `resolution`: (estimated, peak) bytes.
fn estimate_and_peak(dir: &Path, preset: &str, resolution: u32) -> (f64, f64) {
    let o = ok(gasvdb()
        .args([
            "bake",
            preset,
            "--resolution",
            &resolution.to_string(),
            "--json",
            "-q",
            "-o",
        ])
        .arg(dir.join(format!("{preset}-{resolution}.vdb"))));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    (
        v["estimated_memory_bytes"].as_f64().unwrap(),
        v["peak_memory_bytes"].as_f64().unwrap(),
    )
}

/// The memory estimate counts every grid a bake writes: a coloured gas's exceeds the same
/// gas without colour, and every glowing or coloured preset's bounds the process's measured
/// peak at two resolutions; at a resolution whose peak would pass 4 GiB the bake is refused
/// before any work, naming the grid.
#[test]
fn the_estimate_counts_every_grid_and_bounds_the_peak() {
    let dir = temp_dir("estimate");
    let (fog, _) = estimate_and_peak(&dir, "patchy-fog", 128);
    let (coloured, _) = estimate_and_peak(&dir, "coloured-fog", 128);
    assert!(
        coloured > fog,
        "coloured-fog {coloured} vs patchy-fog {fog}"
    );
    for preset in ["fire-column", "candle", "coloured-fog"] {
        for resolution in [96, 320] {
            let (estimate, peak) = estimate_and_peak(&dir, preset, resolution);
            eprintln!(
                "{preset} at {resolution}: estimate {estimate:.3e}, peak {peak:.3e} bytes ({:.2}×)",
                estimate / peak
            );
            assert!(
                estimate >= peak,
                "{preset} at {resolution}: estimate {estimate} under the peak {peak}"
            );
        }
        std::fs::remove_dir_all(&dir).ok();
        std::fs::create_dir_all(&dir).unwrap();
    }
    let o = gasvdb()
        .args(["bake", "coloured-fog", "--resolution", "1400", "-q", "-o"])
        .arg(dir.join("big.vdb"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("color grid"),
        "{}",
        text(&o.stderr)
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Two frame patterns that differ in one byte that is not UTF-8 write two sequences: the
/// pattern is expanded on its bytes, not on a lossy text of them.
#[test]
fn non_utf8_frame_patterns_keep_their_bytes() {
    use std::ffi::OsStr;
    use std::os::unix::ffi::OsStrExt;
    let dir = temp_dir("bytes");
    for b in [0xfeu8, 0xfd] {
        let mut name = b"o".to_vec();
        name.push(b);
        name.extend_from_slice(b".####.vdb");
        ok(gasvdb()
            .args([
                "bake",
                "basic-gas-pow1",
                "--resolution",
                "8",
                "--frames",
                "1-2",
                "--no-shadows",
                "-q",
                "-o",
            ])
            .arg(dir.join(OsStr::from_bytes(&name))));
    }
    let mut names: Vec<Vec<u8>> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().as_bytes().to_vec())
        .collect();
    names.sort();
    let want: Vec<Vec<u8>> = [
        b"o\xfd.0001.vdb",
        b"o\xfd.0002.vdb",
        b"o\xfe.0001.vdb",
        b"o\xfe.0002.vdb",
    ]
    .iter()
    .map(|n| n.to_vec())
    .collect();
    assert_eq!(names, want);
    std::fs::remove_dir_all(&dir).ok();
}

/// A pid no process has (past Linux's largest, 2²²).
const DEAD_PID: u32 = 4_194_305;

/// A killed `render --apng` leaves its movie's temporary file; the next render into that
/// folder — a resume with `--skip-existing`, which names no movie — removes it, and a
/// temporary file of a live process, or another's file, is left alone.
#[test]
fn a_resumed_render_sweeps_a_killed_movies_temporary_file() {
    let dir = temp_dir("apng-tmp");
    let stale = dir.join(format!(".movie.png.{DEAD_PID}.Ab3dEf.gasvdb-tmp"));
    let live = dir.join(format!(
        ".movie.png.{}.Zz9yXw.gasvdb-tmp",
        std::process::id()
    ));
    let theirs = dir.join("notes.txt.gasvdb-tmp");
    for f in [&stale, &live, &theirs] {
        std::fs::write(f, b"partial").unwrap();
    }
    // A real kill too, mid-movie: whatever it leaves, the resume sweeps.
    let mut child = gasvdb()
        .args([
            "render",
            "smoke-column",
            "--frames",
            "1-6",
            "--width",
            "64",
            "--height",
            "48",
            "--spp",
            "4",
            "-q",
            "--apng",
        ])
        .arg(dir.join("movie.png"))
        .arg("-o")
        .arg(dir.join("f.####.png"))
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(700));
    child.kill().ok();
    child.wait().ok();
    ok(gasvdb()
        .args([
            "render",
            "smoke-column",
            "--frames",
            "1-6",
            "--width",
            "64",
            "--height",
            "48",
            "--spp",
            "4",
            "-q",
            "--skip-existing",
            "-o",
        ])
        .arg(dir.join("f.####.png")));
    let left: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".gasvdb-tmp"))
        .collect();
    let mut left = left;
    left.sort();
    let mut want = vec![
        live.file_name().unwrap().to_string_lossy().into_owned(),
        "notes.txt.gasvdb-tmp".to_string(),
    ];
    want.sort();
    assert_eq!(
        left, want,
        "only the live process's and the foreign file remain"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// The format written is the one the output's name says: `--format` that the name
/// contradicts is refused (exit 2, nothing written), and a `.nvdb` name alone writes NanoVDB.
#[test]
fn the_format_and_the_name_agree() {
    let dir = temp_dir("format");
    let o = gasvdb()
        .args([
            "bake",
            "basic-gas-pow1",
            "--resolution",
            "8",
            "--format",
            "nanovdb",
            "-q",
            "-o",
        ])
        .arg(dir.join("x.vdb"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("named .vdb but nanovdb"),
        "{}",
        text(&o.stderr)
    );
    assert!(!dir.join("x.vdb").exists());
    ok(gasvdb()
        .args(["bake", "basic-gas-pow1", "--resolution", "8", "-q", "-o"])
        .arg(dir.join("y.nvdb")));
    assert_eq!(
        &std::fs::read(dir.join("y.nvdb")).unwrap()[..8],
        b"NanoVDB0"
    );
    ok(gasvdb()
        .args([
            "bake",
            "smoke-column",
            "--resolution",
            "8",
            "--frames",
            "1-2",
            "-q",
            "-o",
        ])
        .arg(dir.join("s.####.nvdb")));
    assert_eq!(
        &std::fs::read(dir.join("s.0002.nvdb")).unwrap()[..8],
        b"NanoVDB0"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// `--grids` naming every grid is checked as one name is: a gas without a flame cannot
/// write `flame`, and the message names an option that exists.
#[test]
fn grids_asked_for_are_each_checked() {
    let dir = temp_dir("grids");
    let all = "density,vel,flame,temperature,color";
    let o = gasvdb()
        .args([
            "bake",
            "basic-gas-pow1",
            "--resolution",
            "8",
            "--grids",
            all,
            "-q",
            "-o",
        ])
        .arg(dir.join("x.vdb"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{}", text(&o.stderr));
    assert!(
        text(&o.stderr).contains("`flame` cannot be written"),
        "{}",
        text(&o.stderr)
    );
    let o = gasvdb()
        .args([
            "bake",
            "fire-column",
            "--resolution",
            "8",
            "--grids",
            "density,vel",
            "-q",
            "-o",
        ])
        .arg(dir.join("y.vdb"))
        .output()
        .unwrap();
    let said = text(&o.stderr);
    assert!(
        said.contains("--frames") && !said.contains("--frame,"),
        "{said}"
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Messages name what is wrong: a choice given a number lists the choices, a section in
/// the other form says which form, every model is listed, and a flame that would be
/// hotter at its tips than at its core, or a core at 0 K, is refused.
#[test]
fn errors_say_what_was_expected() {
    let dir = temp_dir("messages");
    let read =
        |name: &str| std::fs::read_to_string(common::root().join("presets").join(name)).unwrap();
    let fog = read("coloured-fog.toml");
    let fire = read("fire-column.toml");
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "index",
            fog.replacen("index = \"turbulence\"", "index = 3", 1),
            "expected one of turbulence, height, density",
        ),
        (
            "emission",
            fire.replacen("\n[emission]", "\n[[emission]]", 1),
            "a preset has one `[emission]` table",
        ),
        (
            "light",
            fire.replacen("\n[[light]]", "\n[light]", 1),
            "write `[[light]]`",
        ),
        ("model", "[model.smok]\n".to_string(), "flame"),
        (
            "two models",
            "[model.steam]\n[model.flame]\n".to_string(),
            "[model.flame]",
        ),
    ];
    for (what, toml, want) in cases {
        let path = dir.join(format!("{}.toml", what.replace(' ', "-")));
        std::fs::write(&path, toml).unwrap();
        let o = gasvdb()
            .arg("bake")
            .arg(&path)
            .args(["-q", "-o"])
            .arg(dir.join("o.vdb"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{what}: {}", text(&o.stderr));
        assert!(
            text(&o.stderr).contains(want),
            "{what}: wanted `{want}` in: {}",
            text(&o.stderr)
        );
    }
    for (set, want) in [
        ("emission.core_temperature=0", "0 < core_temperature"),
        ("emission.tip_temperature=3000", "no hotter than the core"),
    ] {
        let o = gasvdb()
            .args(["bake", "fire-column", "--set", set, "-q", "-o"])
            .arg(dir.join("o.vdb"))
            .output()
            .unwrap();
        assert_eq!(o.status.code(), Some(2), "{set}");
        assert!(text(&o.stderr).contains(want), "{set}: {}", text(&o.stderr));
    }
    std::fs::remove_dir_all(&dir).ok();
}

/// `gasvdb schema` is the command line's twin of Python's `gasvdb.schema()`: every key,
/// one line each, or as JSON; a section filters; a section no key has is refused.
#[test]
fn schema_lists_every_key() {
    let all = ok(gasvdb().args(["schema", "--json"]));
    let keys: Vec<serde_json::Value> = serde_json::from_slice(&all.stdout).unwrap();
    assert_eq!(keys.len(), gasvdb::preset::schema().len());
    let emission = text(&ok(gasvdb().args(["schema", "emission"])).stdout);
    assert!(
        emission.lines().all(|l| l.starts_with("emission.")),
        "{emission}"
    );
    assert!(
        emission.contains("emission.core_temperature") && emission.contains("kelvin"),
        "{emission}"
    );
    let o = gasvdb().args(["schema", "nosuch"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
}

/// A `.nvdb` without a checksum whose map holds a voxel size 32-bit floats cannot hold
/// (1e-300) is refused by the reader, naming the map, not blamed on a preset key the file
/// does not have.
#[test]
fn a_nanovdb_map_beyond_32_bit_floats_is_refused() {
    let dir = temp_dir("nvdb-map");
    let file = dir.join("x.nvdb");
    ok(gasvdb()
        .args([
            "bake",
            "basic-gas-pow1",
            "--resolution",
            "16",
            "--no-shadows",
            "-q",
            "-o",
        ])
        .arg(&file));
    let mut bytes = std::fs::read(&file).unwrap();
    let grids = u16::from_le_bytes([bytes[12], bytes[13]]) as usize;
    let mut at = 16;
    for _ in 0..grids {
        let name = u32::from_le_bytes(bytes[at + 136..at + 140].try_into().unwrap()) as usize;
        at += 176 + name;
    }
    // The first grid's buffer: its checksum made NanoVDB's "none", its map's first
    // element 1e-300.
    bytes[at + 8..at + 16].copy_from_slice(&u64::MAX.to_le_bytes());
    bytes[at + 296 + 88..at + 296 + 96].copy_from_slice(&1e-300f64.to_le_bytes());
    std::fs::write(&file, &bytes).unwrap();
    for args in [
        &["info"][..],
        &[
            "render", "--width", "8", "--height", "6", "--spp", "1", "-q", "-o", "r.exr",
        ][..],
    ] {
        let o = gasvdb()
            .args(args)
            .arg(&file)
            .current_dir(&dir)
            .output()
            .unwrap();
        let said = text(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {said}");
        assert!(
            said.contains("32-bit floats") && !said.contains("grid.resolution"),
            "{args:?}: {said}"
        );
    }
    std::fs::remove_dir_all(&dir).ok();
}
