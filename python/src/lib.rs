//! The native part of the Python package `gasvdb`: a thin layer over the gasvdb library,
//! as the command line is. Every rule (ranges, budgets, outputs, frames) is the library's;
//! this file turns Python values into the library's and its results and errors back:
//!
//! | Python | library |
//! |---|---|
//! | `presets()` | `preset::EMBEDDED`, each loaded |
//! | `schema()` | `preset::schema()`: every key's type, default, range, unit and doc |
//! | `preset(name, set=…, shape_mesh=…, vessel_mesh=…, path=…, obstacles=…)` | `preset::load_with_meshes`: the resolved preset as a dict |
//! | `bake(preset, output, …, shape_mesh=…, vessel_mesh=…, path=…, obstacles=…)` | `pipeline::bake_file` / `pipeline::bake_sequence` → the summary `bake --json` prints |
//! | `info(path)` | `pipeline::file_info`: what `info --json` prints |
//! | `export_obj(input, output, …)` | `pipeline::export_obj`: the surfaces as OBJ and MTL |
//! | `frame_path(pattern, frame)` | `pipeline::FramePattern` |
//! | `GasvdbError` | `JobError`, `PresetError`: the command line's message |
//!
//! The work runs with the GIL released; a `progress(fraction)` callback is called from the
//! worker threads from time to time (its `False` cancels the job).

use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use gasvdb::pipeline::{self, FramePattern, FrameRange, SequenceOptions};
use gasvdb::preset::{self, Override};
use gasvdb::{BakeOptions, Progress};
use pyo3::exceptions::{PyException, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

pyo3::create_exception!(
    gasvdb,
    GasvdbError,
    PyException,
    "A gasvdb job failed: the message is the command line's for the same input."
);

/// The library's error as a `GasvdbError`.
fn error(e: impl std::fmt::Display) -> PyErr {
    GasvdbError::new_err(e.to_string())
}

/// Any Python value of a preset key as TOML: bool, int, float, str, or a list of them.
fn toml_of(v: &Bound<'_, PyAny>) -> PyResult<toml::Value> {
    if v.is_instance_of::<PyBool>() {
        Ok(toml::Value::Boolean(v.extract()?))
    } else if v.is_instance_of::<PyInt>() {
        // A preset's whole numbers are TOML's, 64 bits: a larger one is bad input, said as
        // the command line says it, not Python's OverflowError.
        v.extract().map(toml::Value::Integer).map_err(|_| {
            error(format!(
                "{} is beyond the 64-bit whole numbers a preset holds",
                v.str().map(|s| s.to_string()).unwrap_or_default()
            ))
        })
    } else if v.is_instance_of::<PyFloat>() {
        Ok(toml::Value::Float(v.extract()?))
    } else if v.is_instance_of::<PyString>() {
        Ok(toml::Value::String(v.extract()?))
    } else if v.is_instance_of::<PyList>() || v.is_instance_of::<PyTuple>() {
        v.try_iter()?
            .map(|i| toml_of(&i?))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array)
    } else if let Ok(seq) = v.try_iter() {
        // Blender's vectors and colours iterate like sequences.
        seq.map(|i| toml_of(&i?))
            .collect::<PyResult<Vec<_>>>()
            .map(toml::Value::Array)
    } else {
        Err(PyTypeError::new_err(format!(
            "a preset value must be a bool, number, string or list of them, found {}",
            v.get_type().name()?
        )))
    }
}

/// The `set` dict as overrides, checked by the library as `--set` is; a key set to `None`
/// (`{"shape": None}`) is taken out of the preset.
fn overrides(set: Option<&Bound<'_, PyDict>>) -> PyResult<Vec<Override>> {
    let mut out = Vec::new();
    for (k, v) in set.into_iter().flat_map(|d| d.iter()) {
        let key: String = k
            .extract()
            .map_err(|_| PyTypeError::new_err("the keys of `set` are dotted preset keys (str)"))?;
        if v.is_none() {
            out.push(Override::removal(&key, "set"));
            continue;
        }
        let value = toml_of(&v).map_err(|e| {
            if e.is_instance_of::<GasvdbError>(v.py()) {
                error(format!("set: key `{key}`: {}", e.value(v.py())))
            } else {
                e
            }
        })?;
        out.push(Override::from_caller(&key, value.to_string(), "set"));
    }
    Ok(out)
}

/// A mesh given as `(vertices, triangles)`: vertices `(x, y, z)` (or a flat sequence of
/// 3·N numbers), triangles of three 0-based vertex indices (or a flat 3·M), in the preset's
/// world units (Y up). The sizes are checked against the library's limits before a value
/// is read, so an array of 10⁸ triangles is refused without being copied.
fn mesh_of(
    what: &str,
    m: &Bound<'_, PyAny>,
) -> PyResult<std::sync::Arc<gasvdb::geometry::TriangleMesh>> {
    use glam::Vec3;
    let (vertices, triangles): (Bound<'_, PyAny>, Bound<'_, PyAny>) = m
        .extract()
        .map_err(|_| PyTypeError::new_err(format!("{what} is (vertices, triangles)")))?;
    let flat = |v: &Bound<'_, PyAny>| -> PyResult<bool> {
        Ok(v.len()? > 0 && v.get_item(0)?.extract::<f64>().is_ok())
    };
    let (nv, nt) = (vertices.len()?, triangles.len()?);
    let (nv, nt) = (
        if flat(&vertices)? { nv / 3 } else { nv },
        if flat(&triangles)? { nt / 3 } else { nt },
    );
    gasvdb::geometry::check_mesh_size(nv as u64, nt as u64)
        .map_err(|e| error(format!("{what}: {e}")))?;
    let positions: Vec<Vec3> = if flat(&vertices)? {
        let v: Vec<f32> = vertices.extract()?;
        v.chunks_exact(3)
            .map(|c| Vec3::new(c[0], c[1], c[2]))
            .collect()
    } else {
        let v: Vec<[f32; 3]> = vertices
            .extract()
            .map_err(|_| PyTypeError::new_err(format!("{what}: vertices are (x, y, z) numbers")))?;
        v.into_iter().map(Vec3::from).collect()
    };
    let triangles: Vec<[u32; 3]> = if flat(&triangles)? {
        let t: Vec<u32> = triangles.extract()?;
        t.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect()
    } else {
        triangles.extract().map_err(|_| {
            PyTypeError::new_err(format!("{what}: triangles are three vertex indices ≥ 0"))
        })?
    };
    // A live preview hands the same arrays again and again: built once (the library's
    // cache of recent meshes, keyed by the arrays' bytes).
    let bytes = |v: &[f32]| v.iter().flat_map(|x| x.to_le_bytes()).collect::<Vec<u8>>();
    let coords: Vec<f32> = positions.iter().flat_map(|p| p.to_array()).collect();
    let indices: Vec<u8> = triangles
        .iter()
        .flatten()
        .flat_map(|i| i.to_le_bytes())
        .collect();
    let key = gasvdb::geometry::mesh_key(&[b"arrays", &bytes(&coords), &indices]);
    gasvdb::geometry::shared_mesh(key, || {
        gasvdb::geometry::TriangleMesh::new(positions, triangles)
    })
    .map_err(|e| error(format!("{what}: {e}")))
}

/// The geometry a caller gives as arrays beside a preset's keys.
struct Arrays<'a, 'py> {
    shape_mesh: Option<&'a Bound<'py, PyAny>>,
    vessel_mesh: Option<&'a Bound<'py, PyAny>>,
    path: Option<&'a Bound<'py, PyAny>>,
    obstacles: Option<&'a Bound<'py, PyAny>>,
}

/// `obstacles=[{"mesh": (vertices, triangles), "influence": d0, "surface": s}, …]`: each
/// with an `influence` is an obstacle added to the `[flow]`; one without takes the place
/// of the preset's next `type = "mesh"` obstacle's file.
fn obstacles_of(list: &Bound<'_, PyAny>) -> PyResult<Vec<preset::InlineObstacle>> {
    let items: Vec<Bound<'_, PyDict>> = list.extract().map_err(|_| {
        PyTypeError::new_err(
            "obstacles is a list of {\"mesh\": (vertices, triangles), \"influence\": d0, \"surface\": s}",
        )
    })?;
    items
        .iter()
        .enumerate()
        .map(|(i, d)| {
            let what = format!("obstacles[{i}]");
            for k in d.keys() {
                let k: String = k.extract()?;
                if !["mesh", "influence", "surface"].contains(&k.as_str()) {
                    return Err(error(format!(
                        "{what}: unknown key `{k}` (its keys: mesh, influence, surface)"
                    )));
                }
            }
            let mesh = d
                .get_item("mesh")?
                .ok_or_else(|| error(format!("{what} needs \"mesh\": (vertices, triangles)")))?;
            let number = |k: &str| -> PyResult<Option<f32>> {
                match d.get_item(k)? {
                    None => Ok(None),
                    Some(v) => v.extract::<f32>().map(Some).map_err(|_| {
                        PyTypeError::new_err(format!("{what}.{k} is a number (world units)"))
                    }),
                }
            };
            let reach = match (number("influence")?, number("surface")?) {
                (Some(d0), s) => Some((d0, s.unwrap_or(0.0))),
                (None, None) => None,
                (None, Some(_)) => {
                    return Err(error(format!(
                        "{what} has a surface but no influence: an obstacle of its own needs both"
                    )));
                }
            };
            Ok(preset::InlineObstacle {
                mesh: mesh_of(&format!("{what}.mesh"), &mesh)?,
                reach,
            })
        })
        .collect()
}

/// Loads `preset` as `bake` and `save_preset` take it: `resolution` (`grid.resolution`,
/// in place of any `grid.voxel_size`), then `set`'s keys, then the arrays.
fn load_with_arguments(
    preset: &str,
    resolution: Option<&Bound<'_, PyAny>>,
    set: Option<&Bound<'_, PyDict>>,
    arrays: Arrays<'_, '_>,
) -> PyResult<preset::LoadedPreset> {
    let mut keys = Vec::new();
    if let Some(r) = whole_arg("resolution", resolution)? {
        keys.push(
            Override::from_caller("grid.resolution", r.to_string(), "resolution")
                .removing("grid.voxel_size"),
        );
    }
    keys.extend(overrides(set)?);
    load_preset(preset, keys, arrays)
}

/// Loads `preset` with `keys` and the meshes and path given as arrays: `shape_mesh` makes
/// (or turns) the `[shape]` a mesh, `vessel_mesh` the `[vessel]`, `path` sets the smoke's
/// `model.smoke_column.path`, `obstacles` the `[flow]`'s mesh obstacles; the library checks
/// them all as it checks a file's.
fn load_preset(
    preset: &str,
    mut keys: Vec<Override>,
    arrays: Arrays<'_, '_>,
) -> PyResult<preset::LoadedPreset> {
    let Arrays {
        shape_mesh,
        vessel_mesh,
        path,
        obstacles,
    } = arrays;
    let mut inline = preset::InlineMeshes::default();
    if let Some(o) = obstacles.filter(|o| !o.is_none()) {
        inline.obstacles = obstacles_of(o)?;
    }
    if let Some(m) = shape_mesh.filter(|m| !m.is_none()) {
        inline.shape = Some(mesh_of("shape_mesh", m)?);
        keys.push(Override::from_caller(
            "shape.kind",
            "\"mesh\"",
            "shape_mesh",
        ));
    }
    if let Some(m) = vessel_mesh.filter(|m| !m.is_none()) {
        inline.vessel = Some(mesh_of("vessel_mesh", m)?);
        keys.push(Override::from_caller(
            "vessel.kind",
            "\"mesh\"",
            "vessel_mesh",
        ));
    }
    if let Some(p) = path.filter(|p| !p.is_none()) {
        let value = toml_of(p)?;
        keys.push(Override::from_caller(
            "model.smoke_column.path",
            value.to_string(),
            "path",
        ));
    }
    preset::load_with_meshes(preset, &keys, &inline).map_err(error)
}

/// A progress callback `progress(fraction) -> bool | None`, called at most every 50 ms (and
/// at the end); `False` cancels. A bake's voxels are its first 60 %, its shadow tables the
/// next 30 %, its writing the rest; a sequence's frames are its whole.
struct Callback {
    callback: Option<Py<PyAny>>,
    sequence: bool,
    total: AtomicU64,
    done: AtomicU64,
    stage: AtomicU32,
    shown: Mutex<(Instant, f64)>,
    cancelled: AtomicBool,
    error: Mutex<Option<PyErr>>,
}

impl Callback {
    fn new(callback: Option<Py<PyAny>>, sequence: bool) -> Self {
        Callback {
            callback,
            sequence,
            total: AtomicU64::new(0),
            done: AtomicU64::new(0),
            stage: AtomicU32::new(0),
            shown: Mutex::new((Instant::now() - Duration::from_secs(1), 0.0)),
            cancelled: AtomicBool::new(false),
            error: Mutex::new(None),
        }
    }

    /// The fraction of the whole job done.
    fn fraction(&self) -> f64 {
        let total = self.total.load(Ordering::Relaxed).max(1) as f64;
        let part = (self.done.load(Ordering::Relaxed) as f64 / total).min(1.0);
        if self.sequence {
            return part;
        }
        let (start, width) = match self.stage.load(Ordering::Relaxed) {
            0 => (0.0, 0.6),
            1 => (0.6, 0.3),
            _ => (0.9, 0.1),
        };
        start + width * part
    }

    /// Calls the callback with `fraction` unless it was called less than 50 ms ago (or
    /// `force`); never with a smaller fraction than before.
    fn report(&self, force: bool) {
        let Some(cb) = &self.callback else {
            return;
        };
        if self.cancelled.load(Ordering::Relaxed) {
            return;
        }
        let fraction = {
            let Ok(mut shown) = self.shown.lock() else {
                return;
            };
            let f = self.fraction().max(shown.1);
            if !force && shown.0.elapsed() < Duration::from_millis(50) {
                return;
            }
            *shown = (Instant::now(), f);
            f
        };
        let keep_going = Python::try_attach(|py| match cb.bind(py).call1((fraction,)) {
            Ok(r) => !matches!(r.extract::<bool>(), Ok(false)),
            Err(e) => {
                if let Ok(mut slot) = self.error.lock() {
                    slot.get_or_insert(e);
                }
                false
            }
        })
        .unwrap_or(false);
        if !keep_going {
            self.cancelled.store(true, Ordering::Relaxed);
        }
    }

    /// The callback's own exception, if it raised one.
    fn take_error(&self) -> Option<PyErr> {
        self.error.lock().ok().and_then(|mut e| e.take())
    }
}

impl Progress for Callback {
    fn begin(&self, total: u64) {
        self.total.store(total, Ordering::Relaxed);
        self.done.store(0, Ordering::Relaxed);
        self.report(false);
    }

    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
        self.report(false);
    }

    fn phase(&self, label: &str, total: u64) {
        let stage = if label.starts_with("shadow table") {
            1
        } else if label.starts_with("writing") {
            2
        } else {
            0
        };
        self.stage.fetch_max(stage, Ordering::Relaxed);
        self.begin(total);
    }

    fn cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

/// A whole-number argument `name` as the command line takes it: `None` when not given, a
/// `GasvdbError` for a bool (Python's `True` is an int, and would bake at 1), anything
/// that is not a whole number, or one past `u64`.
fn whole_arg(name: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<u64>> {
    let Some(v) = v.filter(|v| !v.is_none()) else {
        return Ok(None);
    };
    if v.is_instance_of::<pyo3::types::PyBool>() {
        return Err(error(format!(
            "{name} is a whole number, not a bool (found {v})"
        )));
    }
    v.extract::<u64>()
        .map(Some)
        .map_err(|_| error(format!("{name} is a whole number >= 0, found {v}")))
}

/// A thread count checked as the command line checks `--threads` (1 to 256).
fn threads_arg(v: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    whole_arg("threads", v)?
        .map(|n| gasvdb::limits::check_threads(n).map_err(|e| error(format!("threads: {e}"))))
        .transpose()
}

/// Runs `work` with the GIL released, on a pool of `threads` (all cores when `None`).
fn detached<T: Send>(
    py: Python<'_>,
    threads: Option<usize>,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    py.detach(|| match threads {
        None => Ok(work()),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map(|pool| pool.install(work))
            .map_err(|e| e.to_string()),
    })
    .map_err(error)
}

/// The embedded presets: a dict each with `name`, `model` and `description`.
#[pyfunction]
fn presets(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    #[derive(serde::Serialize)]
    struct Entry {
        name: &'static str,
        model: &'static str,
        description: String,
    }
    let mut list = Vec::new();
    for (name, _) in preset::EMBEDDED {
        let p = preset::load(name).map_err(error)?.preset;
        list.push(Entry {
            name,
            model: p.model.name(),
            description: p.description,
        });
    }
    Ok(pythonize::pythonize(py, &list)?)
}

/// Every preset key: a dict each with `key`, `section`, `name`, `type`, `choices`,
/// `default`, `min`, `max`, `min_exclusive`, `max_exclusive`, `range`, `unit`, `doc` and
/// `optional`, from the tables the validation checks against.
#[pyfunction]
fn schema(py: Python<'_>) -> PyResult<Bound<'_, PyAny>> {
    Ok(pythonize::pythonize(py, &preset::schema())?)
}

/// A preset (an embedded name or a file), with `set` merged in and validated, as a dict
/// of its TOML; `animation` holds the effective `velocity` and `evolution` (the model's
/// when the preset sets none), and `sampling` the voxel size and pixel size of its grid.
#[pyfunction]
#[pyo3(signature = (preset, *, set=None, shape_mesh=None, vessel_mesh=None, path=None, obstacles=None))]
fn load<'py>(
    py: Python<'py>,
    preset: &str,
    set: Option<&Bound<'py, PyDict>>,
    shape_mesh: Option<&Bound<'py, PyAny>>,
    vessel_mesh: Option<&Bound<'py, PyAny>>,
    path: Option<&Bound<'py, PyAny>>,
    obstacles: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let arrays = Arrays {
        shape_mesh,
        vessel_mesh,
        path,
        obstacles,
    };
    let loaded = load_preset(preset, overrides(set)?, arrays)?;
    let p = &loaded.preset;
    let mut value = toml::Value::try_from(p).map_err(error)?;
    let sampling = p
        .sampling(None)
        .map_err(|(k, m)| error(format!("key `{k}`: {m}")))?;
    if let Some(t) = value.as_table_mut() {
        let mut animation = t
            .get("animation")
            .and_then(|a| a.as_table())
            .cloned()
            .unwrap_or_default();
        let v = p.velocity();
        let f = |x: f32| toml::Value::Float(f64::from(x));
        animation.insert(
            "velocity".into(),
            toml::Value::Array(vec![f(v.x), f(v.y), f(v.z)]),
        );
        animation.insert("evolution".into(), f(p.evolution()));
        animation.insert("fps".into(), f(p.animation.fps()));
        let [a, b] = p.animation.frames();
        animation.insert(
            "frames".into(),
            toml::Value::Array(vec![
                toml::Value::Integer(a.into()),
                toml::Value::Integer(b.into()),
            ]),
        );
        t.insert("animation".into(), toml::Value::Table(animation));
        let mut s = toml::Table::new();
        s.insert("voxel_size".into(), f(sampling.voxel_size));
        s.insert("pixel_size".into(), f(sampling.pixel_size));
        t.insert("sampling".into(), toml::Value::Table(s));
        t.insert("name".into(), toml::Value::String(loaded.name.clone()));
    }
    gasvdb::tidy_floats(&mut value);
    Ok(pythonize::pythonize(py, &value)?)
}

/// Frames from `None` (a still), an int (one frame) or `(first, last[, step])`.
fn frames_of(frames: Option<&Bound<'_, PyAny>>) -> PyResult<Option<FrameRange>> {
    let Some(f) = frames else {
        return Ok(None);
    };
    if f.is_none() {
        return Ok(None);
    }
    let range = if let Ok(n) = f.extract::<u32>() {
        FrameRange::single(n)
    } else if let Ok((a, b)) = f.extract::<(u32, u32)>() {
        FrameRange::new(a, b, 1)
    } else if let Ok((a, b, s)) = f.extract::<(u32, u32, u32)>() {
        FrameRange::new(a, b, s)
    } else {
        return Err(PyTypeError::new_err(
            "frames is None, a frame number or (first, last[, step])",
        ));
    };
    range.map(Some).map_err(error)
}

/// Bakes `preset` (an embedded name or a file) into `output` (`NAME.####.vdb` for
/// frames), as `gasvdb bake` does, and returns the summary `bake --json` prints (for
/// `frames`, the sequence's, with one summary per frame).
///
/// - `set`: preset keys and values (`{"model.smoke_column.density_scale": 0.5}`), merged
///   in and validated as `--set` is;
/// - `resolution`: `grid.resolution` (voxels along the longest axis);
/// - `frames`: `None` (the still), a frame, or `(first, last[, step])`;
/// - `up`: `"y"` or `"z"` (Blender); `shadows`: build shadow tables (a sidecar);
/// - `progress(fraction)`: called from time to time; `False` cancels (`GasvdbError`);
/// - `threads`: worker threads (default all cores); the file is the same for any number;
/// - `shape_mesh=(vertices, triangles)`: the `[shape]`'s mesh as arrays (the preset's
///   `[shape]` becomes a mesh one, its other keys kept); `vessel_mesh` likewise for the
///   `[vessel]` (the steam's, the soot's or the flame's); `path=[(x, y, z), …]`: the smoke's `model.smoke_column.path`;
/// - `obstacles=[{"mesh": (vertices, triangles), "influence": d0, "surface": s}, …]`: mesh
///   obstacles the `[flow]` carries the gas around (in the preset's frame): each with an
///   `influence` is added, one without takes the place of the preset's next mesh obstacle;
/// - `max_memory`: the job's memory limit in bytes (`--max-memory`; default 4 GiB);
/// - `grids`: the grids to write, `density` among them (`["density", "temperature",
///   "flame", "color"]`; `--grids`); default every grid the preset makes.
#[pyfunction]
#[allow(clippy::too_many_arguments)]
#[pyo3(signature = (preset, output, *, set=None, resolution=None, frames=None, up="y", shadows=true, progress=None, threads=None, shape_mesh=None, vessel_mesh=None, path=None, max_memory=None, grids=None, obstacles=None))]
fn bake<'py>(
    py: Python<'py>,
    preset: &str,
    output: PathBuf,
    set: Option<&Bound<'py, PyDict>>,
    resolution: Option<&Bound<'py, PyAny>>,
    frames: Option<&Bound<'py, PyAny>>,
    up: &str,
    shadows: bool,
    progress: Option<Py<PyAny>>,
    threads: Option<&Bound<'py, PyAny>>,
    shape_mesh: Option<&Bound<'py, PyAny>>,
    vessel_mesh: Option<&Bound<'py, PyAny>>,
    path: Option<&Bound<'py, PyAny>>,
    max_memory: Option<&Bound<'py, PyAny>>,
    grids: Option<&Bound<'py, PyAny>>,
    obstacles: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let threads = threads_arg(threads)?;
    let grids = match grids {
        None => gasvdb::pipeline::GridSet::ALL,
        Some(g) if g.is_none() => gasvdb::pipeline::GridSet::ALL,
        Some(g) => {
            if g.is_instance_of::<pyo3::types::PyString>() {
                return Err(PyTypeError::new_err(
                    "grids is a list of grid names, such as [\"density\", \"temperature\"], not one string",
                ));
            }
            let names: Vec<String> = g
                .extract()
                .map_err(|_| PyTypeError::new_err("grids is a list of grid names (str)"))?;
            gasvdb::pipeline::GridSet::parse(&names).map_err(error)?
        }
    };
    let max_memory = whole_arg("max_memory", max_memory)?;
    let arrays = Arrays {
        shape_mesh,
        vessel_mesh,
        path,
        obstacles,
    };
    let loaded = load_with_arguments(preset, resolution, set, arrays)?;
    let up = match up {
        "y" | "Y" => gasvdb::grid::UpAxis::Y,
        "z" | "Z" => gasvdb::grid::UpAxis::Z,
        other => return Err(error(format!("up is \"y\" or \"z\", found `{other}`"))),
    };
    let options = BakeOptions {
        shadows: shadows.then_some(gasvdb::shadow::ShadowSource::Grid),
        up,
        max_memory: max_memory.unwrap_or(gasvdb::limits::DEFAULT_MAX_MEMORY),
        grids,
        ..BakeOptions::default()
    };
    let frames = frames_of(frames)?;
    let callback = Callback::new(progress, frames.is_some());
    let summary = detached(
        py,
        threads,
        || -> Result<serde_json_free::Summary, gasvdb::JobError> {
            let write = Default::default();
            match frames {
                None => {
                    let (baked, written) =
                        pipeline::bake_file(&loaded, &options, &output, &write, &callback)?;
                    Ok(serde_json_free::Summary::Still(Box::new(baked.summary(
                        &loaded.name,
                        &output,
                        &written,
                    ))))
                }
                Some(range) => pipeline::bake_sequence(
                    &loaded,
                    &options,
                    &FramePattern::new(&output),
                    &range,
                    &SequenceOptions {
                        skip_existing: false,
                        write,
                        ..Default::default()
                    },
                    &callback,
                    &mut |_| {},
                )
                .map(serde_json_free::Summary::Sequence),
            }
        },
    )?;
    if let Some(e) = callback.take_error() {
        return Err(e);
    }
    let summary = summary.map_err(error)?;
    callback
        .done
        .store(callback.total.load(Ordering::Relaxed), Ordering::Relaxed);
    callback.stage.store(2, Ordering::Relaxed);
    callback.report(true);
    if let Some(e) = callback.take_error() {
        return Err(e);
    }
    // The bake's warnings (doubtful meshes, an empty grid) as Python warnings too, once
    // each; they are also in the summary's `warnings`.
    let mut seen: Vec<&String> = Vec::new();
    let all: Vec<&String> = match &summary {
        serde_json_free::Summary::Still(s) => s.warnings.iter().collect(),
        serde_json_free::Summary::Sequence(r) => {
            r.frames.iter().flat_map(|f| f.warnings.iter()).collect()
        }
    };
    for w in all {
        if !seen.contains(&w) {
            seen.push(w);
            let message = std::ffi::CString::new(format!("gasvdb: {w}"))
                .unwrap_or_else(|_| c"gasvdb: a warning".to_owned());
            PyErr::warn(
                py,
                &py.get_type::<pyo3::exceptions::PyUserWarning>(),
                &message,
                1,
            )?;
        }
    }
    Ok(pythonize::pythonize(py, &summary)?)
}

/// Saves `preset` as a preset file at `output`, as loaded with `set`, `resolution` and the
/// arrays (`shape_mesh`, `vessel_mesh`, `path`, `obstacles`, as `bake` takes them): each
/// mesh given as arrays is written beside it as `STEM.shape.obj`, `STEM.vessel.obj` or
/// `STEM.obstacle-K.obj`, named by the file and pinned by its digest. `gasvdb bake` of the
/// file makes the density `bake` makes of the same arguments, to its `gasvdb:digest`
/// (with `--up z --no-shadows --frames F` for `up="z", shadows=False, frames=F`).
/// Returns `{"preset": path, "meshes": [paths]}`.
#[pyfunction]
#[pyo3(signature = (preset, output, *, set=None, resolution=None, shape_mesh=None, vessel_mesh=None, path=None, obstacles=None))]
#[allow(clippy::too_many_arguments)]
fn save_preset<'py>(
    py: Python<'py>,
    preset: &str,
    output: PathBuf,
    set: Option<&Bound<'py, PyDict>>,
    resolution: Option<&Bound<'py, PyAny>>,
    shape_mesh: Option<&Bound<'py, PyAny>>,
    vessel_mesh: Option<&Bound<'py, PyAny>>,
    path: Option<&Bound<'py, PyAny>>,
    obstacles: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let arrays = Arrays {
        shape_mesh,
        vessel_mesh,
        path,
        obstacles,
    };
    let loaded = load_with_arguments(preset, resolution, set, arrays)?;
    let saved = pipeline::save_preset(&loaded, &output, &Default::default()).map_err(error)?;
    Ok(pythonize::pythonize(py, &saved)?)
}

/// The summaries `bake` returns.
mod serde_json_free {
    use gasvdb::pipeline::{BakeSummary, SequenceReport};

    /// A still's summary, or a sequence's.
    #[derive(serde::Serialize)]
    #[serde(untagged)]
    pub(crate) enum Summary {
        /// One file.
        Still(Box<BakeSummary>),
        /// Frames.
        Sequence(SequenceReport<BakeSummary>),
    }
}

/// What is in a `.vdb` file: the dict `gasvdb info --json` prints (grids, their counts,
/// bounds, values, metadata, and for gasvdb's density grids the `gasvdb` facts an
/// importer needs).
#[pyfunction]
fn info(py: Python<'_>, path: PathBuf) -> PyResult<Bound<'_, PyAny>> {
    let info = py.detach(|| pipeline::file_info(&path)).map_err(error)?;
    Ok(pythonize::pythonize(py, &info)?)
}

/// Writes the surfaces of `input` (a preset or one of our `.vdb` files, with `set` merged
/// in) as the OBJ `output` and its MTL, as `gasvdb export obj` does; an infinite plane (the
/// teacup's table) becomes a square of half side `plane_size` world units. Returns how many
/// surfaces were written.
#[pyfunction]
#[pyo3(signature = (input, output, *, set=None, plane_size=None))]
fn export_obj(
    input: &str,
    output: PathBuf,
    set: Option<&Bound<'_, PyDict>>,
    plane_size: Option<f32>,
) -> PyResult<usize> {
    pipeline::export_obj(input, &overrides(set)?, &output, plane_size).map_err(error)
}

/// The file of `frame` in `pattern`: each run of `#` is the frame number, zero-padded.
#[pyfunction]
fn frame_path(pattern: PathBuf, frame: u32) -> String {
    FramePattern::new(pattern).path(frame).display().to_string()
}

#[pymodule]
mod _native {
    #[pymodule_export]
    use super::{
        GasvdbError, bake, export_obj, frame_path, info, load, presets, save_preset, schema,
    };

    #[pymodule_init]
    fn init(m: &pyo3::Bound<'_, pyo3::types::PyModule>) -> pyo3::PyResult<()> {
        use pyo3::types::PyModuleMethods;
        m.add("__version__", env!("CARGO_PKG_VERSION"))
    }
}
