//! Up front means up front: what can be checked is checked before any work, the same way
//! for every command, and the messages say what the user typed wrong in its own words.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn gasvdb() -> Command {
    Command::new(env!("CARGO_BIN_EXE_gasvdb"))
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("gasvdb-upfront-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn err(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn run(dir: &Path, args: &[&str]) -> Output {
    gasvdb().current_dir(dir).args(args).output().unwrap()
}

/// `gasvdb WORDS` (split at spaces) in `dir`.
fn words(dir: &Path, line: &str) -> Output {
    run(dir, &line.split_whitespace().collect::<Vec<_>>())
}

#[test]
fn option_values_are_refused_with_their_real_ranges() {
    let dir = temp("ranges");
    for (value, not) in [
        ("abc", "4294967295"),
        ("-5", "-- -5"),
        ("0", "4294967295"),
        ("20000", "4294967295"),
    ] {
        let o = run(&dir, &["bake", "steam-teacup", "--resolution", value, "-q"]);
        assert_eq!(o.status.code(), Some(2), "{value}");
        let e = err(&o);
        assert!(
            e.contains("1 to 16384") && e.contains("grid.resolution"),
            "{value}: {e}"
        );
        assert!(!e.contains(not), "{value}: {e}");
    }
    // An unambiguous prefix of an option is that option (not a suggestion of another).
    let o = run(
        &dir,
        &["bake", "steam-teacup", "--res", "8", "-q", "-o", "p.vdb"],
    );
    assert!(o.status.success(), "{}", err(&o));
    assert!(!err(&o).contains("frame-step"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_sequence_with_a_missing_frame_renders_nothing() {
    let dir = temp("missing-frame");
    let o = run(
        &dir,
        &[
            "bake",
            "smoke-column",
            "--resolution",
            "24",
            "--frames",
            "1-3",
            "-q",
            "-o",
            "s.####.vdb",
        ],
    );
    assert!(o.status.success(), "{}", err(&o));
    std::fs::remove_file(dir.join("s.0002.vdb")).unwrap();
    let o = run(
        &dir,
        &[
            "render",
            "s.####.vdb",
            "--frames",
            "1-3",
            "--width",
            "8",
            "--height",
            "6",
            "-q",
            "-o",
            "out/f.####.png",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err(&o).contains("s.0002.vdb") && err(&o).contains("missing"),
        "{}",
        err(&o)
    );
    assert!(!dir.join("out/f.0001.png").exists(), "no frame is rendered");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn frames_of_one_file_are_refused() {
    let dir = temp("one-file-frames");
    assert!(
        run(
            &dir,
            &[
                "bake",
                "steam-teacup",
                "--resolution",
                "16",
                "-q",
                "-o",
                "a.vdb"
            ]
        )
        .status
        .success()
    );
    let o = run(
        &dir,
        &[
            "render",
            "a.vdb",
            "--frames",
            "1-3",
            "--width",
            "8",
            "--height",
            "6",
            "-o",
            "f.####.png",
        ],
    );
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("one .vdb file"), "{}", err(&o));
    // And a sequence's name without --frames says how.
    let o = run(&dir, &["render", "a.####.vdb", "-o", "x.png"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(err(&o).contains("--frames"), "{}", err(&o));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn an_animated_png_is_written_as_the_frames_come() {
    let dir = temp("apng");
    let movie = "render smoke-column --resolution 24 --frames 1-3 --width 16 --height 12 -q -o f.####.png --apng";
    let o = words(&dir, &format!("{movie} movie/m.png"));
    assert!(o.status.success(), "{}", err(&o));
    let bytes = std::fs::read(dir.join("movie/m.png")).unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().unwrap();
    assert_eq!(
        reader.info().animation_control.map(|a| a.num_frames),
        Some(3)
    );
    // A movie cannot skip frames.
    let o = words(&dir, &format!("{movie} m2.png --skip-existing"));
    assert_eq!(o.status.code(), Some(2), "{}", err(&o));
    std::fs::remove_dir_all(&dir).ok();
}

/// The Python tools say which option is wrong and pass gasvdb's own message through,
/// before Blender or Mitsuba is even imported (any Python 3 runs this far).
#[test]
fn the_python_tools_name_bad_options_and_pass_gasvdbs_messages() {
    let py = "python3";
    let script = root().join("tools/blender/import_gas.py");
    let o = Command::new(py)
        .arg(&script)
        .args(["x.vdb", "--rendr", "a.exr"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err(&o).contains("--rendr") && err(&o).contains("usage"),
        "{}",
        err(&o)
    );
    let o = Command::new(py)
        .arg(&script)
        .arg("/no/such/file.vdb")
        .env("GASVDB", env!("CARGO_BIN_EXE_gasvdb"))
        .output()
        .unwrap();
    assert_ne!(o.status.code(), Some(0));
    let e = err(&o);
    assert!(
        e.contains("/no/such/file.vdb") && !e.contains("Traceback"),
        "{e}"
    );
    let o = Command::new(py)
        .arg(root().join("tools/mitsuba/render.py"))
        .args(["/no/such/scene.xml", "-o", "x.exr"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(
        err(&o).contains("no such file") && !err(&o).contains("Traceback"),
        "{}",
        err(&o)
    );
}

#[test]
fn summaries_say_what_they_count() {
    let dir = temp("summaries");
    let o = run(
        &dir,
        &["bake", "steam-teacup", "--resolution", "16", "-o", "a.vdb"],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("+ sidecar"), "{out}");
    let o = run(
        &dir,
        &[
            "export",
            "mitsuba",
            "steam-teacup",
            "--resolution",
            "16",
            "-o",
            "m/",
        ],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success() && !out.contains("//"), "{out}");
    let o = run(
        &dir,
        &[
            "render",
            "steam-teacup",
            "--resolution",
            "16",
            "--direct",
            "--width",
            "8",
            "--height",
            "6",
            "-o",
            "d.png",
        ],
    );
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(out.contains("shadows: table (model)"), "{out}");
    std::fs::remove_dir_all(&dir).ok();
}
