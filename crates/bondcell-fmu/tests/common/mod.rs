//! Shared by the tests: model files, a C compiler check, and a minimal
//! FMI 2.0 importer over `dlopen` (Linux x86-64, as the FMUs are).
#![allow(dead_code)]

use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::os::unix::ffi::OsStrExt;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

pub fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A model file of the workspace (`models/road.bg`) or of this crate's
/// tests (`tests/models/switching.bg`).
pub fn model_path(rel: &str) -> PathBuf {
    if let Some(r) = rel.strip_prefix("tests/") {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests").join(r)
    } else {
        workspace().join(rel)
    }
}

pub fn load(rel: &str) -> bondcell_lang::Model {
    let path = model_path(rel);
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let name = path.file_name().unwrap().to_string_lossy().into_owned();
    bondcell_lang::load(&name, &text).unwrap_or_else(|e| panic!("{rel}: {e:?}"))
}

/// Every model file that `bondcell check` accepts, and the crate's own.
pub fn sound_models() -> Vec<String> {
    let mut v = Vec::new();
    for dir in ["models", "models/reference"] {
        for e in std::fs::read_dir(workspace().join(dir)).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            // Refused by the export: derivative causality on an input.
            if name.ends_with(".bg") && name != "fig9_extended_cell.bg" {
                v.push(format!("{dir}/{name}"));
            }
        }
    }
    v.sort();
    v.push("tests/models/nonlinear_loop.bg".into());
    v.push("tests/models/switching.bg".into());
    v
}

/// The controller's static library, `libbondcell_cellctl_c.a`, which
/// cargo builds for these tests (a dev-dependency whose library is also a
/// `staticlib`): in the profile directory when it was built as a root,
/// else the newest in `deps/`.
pub fn cellctl_static_library() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let profile = deps.parent().unwrap();
    let mut found: Vec<PathBuf> = std::fs::read_dir(deps)
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let n = p.file_name().unwrap().to_string_lossy();
            n.starts_with("libbondcell_cellctl_c-") && n.ends_with(".a")
        })
        .collect();
    found.push(profile.join("libbondcell_cellctl_c.a"));
    found
        .into_iter()
        .filter(|p| p.is_file())
        .max_by_key(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
        .expect("libbondcell_cellctl_c.a is built with the tests")
}

/// A scratch directory under the target directory, emptied.
pub fn scratch(name: &str) -> PathBuf {
    let d = bondcell_fmu::fmpy::target_dir()
        .join("bondcell-fmu-tests")
        .join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The FMU of a model file, built (panics on failure: every test here
/// needs the C compiler, as `bondcell export fmu` does).
pub fn export(rel: &str, kind: bondcell_fmu::Kind, substep: Option<f64>) -> bondcell_fmu::Fmu {
    let model = load(rel);
    let stem = Path::new(rel)
        .file_stem()
        .unwrap()
        .to_string_lossy()
        .into_owned();
    let mut o = bondcell_fmu::Options::new(&stem, kind);
    o.substep = substep;
    bondcell_fmu::export(&model, &o).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

// ----- a minimal importer ---------------------------------------------

#[link(name = "dl")]
extern "C" {
    fn dlopen(filename: *const c_char, flag: c_int) -> *mut c_void;
    fn dlsym(handle: *mut c_void, symbol: *const c_char) -> *mut c_void;
    fn dlclose(handle: *mut c_void) -> c_int;
    fn dlerror() -> *mut c_char;
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

pub type Status = c_int;
pub const OK: Status = 0;
pub const ERROR: Status = 3;
pub const DISCARD: Status = 2;

/// The messages the FMU logged, for every instance of the process.
pub static LOG: Mutex<Vec<String>> = Mutex::new(Vec::new());

/// The logger. FMI declares it variadic; the runtime always calls it with
/// the format `"%s"` and one string argument, which the x86-64 System V
/// convention passes in the same register whether or not the callee is
/// variadic, so a plain six-argument function reads it.
extern "C" fn logger(
    _env: *mut c_void,
    name: *const c_char,
    status: c_int,
    category: *const c_char,
    fmt: *const c_char,
    arg: *const c_char,
) {
    // SAFETY: the runtime passes NUL-terminated strings (fmt is "%s").
    let s = |p: *const c_char| unsafe {
        if p.is_null() {
            String::new()
        } else {
            CStr::from_ptr(p).to_string_lossy().into_owned()
        }
    };
    let msg = if s(fmt) == "%s" { s(arg) } else { s(fmt) };
    LOG.lock()
        .unwrap()
        .push(format!("[{}] {} {status}: {msg}", s(category), s(name)));
}

extern "C" fn alloc(n: usize, size: usize) -> *mut c_void {
    // SAFETY: plain calloc.
    unsafe { calloc(n, size) }
}

extern "C" fn release(p: *mut c_void) {
    // SAFETY: pointers the FMU got from `alloc`.
    unsafe { free(p) }
}

#[repr(C)]
struct Callbacks {
    logger: extern "C" fn(
        *mut c_void,
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const c_char,
    ),
    allocate: extern "C" fn(usize, usize) -> *mut c_void,
    free: extern "C" fn(*mut c_void),
    step_finished: *const c_void,
    env: *mut c_void,
}

static CALLBACKS: Callbacks = Callbacks {
    logger,
    allocate: alloc,
    free: release,
    step_finished: std::ptr::null(),
    env: std::ptr::null_mut(),
};

// SAFETY: immutable function pointers and nulls.
unsafe impl Sync for Callbacks {}

/// A loaded FMU binary.
pub struct Binary {
    handle: *mut c_void,
    pub guid: String,
}

impl Binary {
    /// Write `fmu`'s shared object to `dir` and load it.
    pub fn load(fmu: &bondcell_fmu::Fmu, dir: &Path) -> Binary {
        Binary::load_bytes(
            &fmu.binary,
            &fmu.sources.model_identifier,
            &fmu.sources.guid,
            dir,
        )
    }

    /// Write a shared object's bytes to `dir/ID.so` and load it.
    pub fn load_bytes(bytes: &[u8], id: &str, guid: &str, dir: &Path) -> Binary {
        let so = dir.join(format!("{id}.so"));
        std::fs::write(&so, bytes).unwrap();
        Binary::open(&so, guid)
    }

    pub fn open(so: &Path, guid: &str) -> Binary {
        let c = CString::new(so.as_os_str().as_bytes()).unwrap();
        // SAFETY: a path string; RTLD_NOW | RTLD_LOCAL.
        let handle = unsafe { dlopen(c.as_ptr(), 2) };
        if handle.is_null() {
            // SAFETY: dlerror after a failed dlopen.
            let e = unsafe { CStr::from_ptr(dlerror()).to_string_lossy().into_owned() };
            panic!("dlopen {}: {e}", so.display());
        }
        Binary {
            handle,
            guid: guid.to_string(),
        }
    }

    pub fn has(&self, name: &str) -> bool {
        let c = CString::new(name).unwrap();
        // SAFETY: an open handle.
        !unsafe { dlsym(self.handle, c.as_ptr()) }.is_null()
    }

    fn sym(&self, name: &str) -> *mut c_void {
        let c = CString::new(name).unwrap();
        // SAFETY: an open handle.
        let p = unsafe { dlsym(self.handle, c.as_ptr()) };
        assert!(!p.is_null(), "the FMU has no {name}");
        p
    }

    /// `fmi2Instantiate` (0 = Model Exchange, 1 = Co-Simulation); null on
    /// failure.
    pub fn instantiate(&self, kind: c_int, guid: &str, name: &str) -> Option<Instance<'_>> {
        type F = unsafe extern "C" fn(
            *const c_char,
            c_int,
            *const c_char,
            *const c_char,
            *const Callbacks,
            c_int,
            c_int,
        ) -> *mut c_void;
        // SAFETY: the fmi2Instantiate prototype.
        let f: F = unsafe { std::mem::transmute(self.sym("fmi2Instantiate")) };
        let name = CString::new(name).unwrap();
        let guid = CString::new(guid).unwrap();
        let res = CString::new("file:///nowhere").unwrap();
        // SAFETY: valid strings and callbacks, which live for the process.
        let c = unsafe {
            f(
                name.as_ptr(),
                kind,
                guid.as_ptr(),
                res.as_ptr(),
                &CALLBACKS,
                0,
                1,
            )
        };
        (!c.is_null()).then_some(Instance { bin: self, c })
    }

    pub fn string(&self, name: &str) -> String {
        type F = unsafe extern "C" fn() -> *const c_char;
        // SAFETY: fmi2GetVersion / fmi2GetTypesPlatform prototypes.
        unsafe {
            let f: F = std::mem::transmute(self.sym(name));
            CStr::from_ptr(f()).to_string_lossy().into_owned()
        }
    }
}

impl Drop for Binary {
    fn drop(&mut self) {
        // SAFETY: opened once, every instance borrowed it and is gone.
        unsafe {
            dlclose(self.handle);
        }
    }
}

/// One FMU instance; freed on drop.
pub struct Instance<'b> {
    bin: &'b Binary,
    c: *mut c_void,
}

macro_rules! call {
    ($self:ident, $name:literal, ($($t:ty),*), ($($a:expr),*)) => {{
        type F = unsafe extern "C" fn(*mut c_void $(, $t)*) -> Status;
        // SAFETY: the fmi2 prototype of this name, and arguments that fit it.
        unsafe {
            let f: F = std::mem::transmute($self.bin.sym($name));
            f($self.c $(, $a)*)
        }
    }};
}

impl Instance<'_> {
    pub fn setup(&mut self, t0: f64) -> Status {
        call!(
            self,
            "fmi2SetupExperiment",
            (c_int, f64, f64, c_int, f64),
            (0, 0.0, t0, 0, 0.0)
        )
    }
    pub fn enter_init(&mut self) -> Status {
        call!(self, "fmi2EnterInitializationMode", (), ())
    }
    pub fn exit_init(&mut self) -> Status {
        call!(self, "fmi2ExitInitializationMode", (), ())
    }
    /// Setup, enter and exit initialization.
    pub fn init(&mut self) {
        assert_eq!(self.setup(0.0), OK);
        assert_eq!(self.enter_init(), OK);
        assert_eq!(self.exit_init(), OK);
    }
    pub fn enter_continuous(&mut self) -> Status {
        call!(self, "fmi2EnterContinuousTimeMode", (), ())
    }
    pub fn enter_event(&mut self) -> Status {
        call!(self, "fmi2EnterEventMode", (), ())
    }
    pub fn get(&mut self, vr: &[u32]) -> Result<Vec<f64>, Status> {
        let mut v = vec![0.0; vr.len()];
        let s = call!(
            self,
            "fmi2GetReal",
            (*const u32, usize, *mut f64),
            (vr.as_ptr(), vr.len(), v.as_mut_ptr())
        );
        if s == OK {
            Ok(v)
        } else {
            Err(s)
        }
    }
    pub fn set(&mut self, vr: &[u32], v: &[f64]) -> Status {
        assert_eq!(vr.len(), v.len());
        call!(
            self,
            "fmi2SetReal",
            (*const u32, usize, *const f64),
            (vr.as_ptr(), vr.len(), v.as_ptr())
        )
    }
    pub fn set_time(&mut self, t: f64) -> Status {
        call!(self, "fmi2SetTime", (f64), (t))
    }
    pub fn set_states(&mut self, x: &[f64]) -> Status {
        call!(
            self,
            "fmi2SetContinuousStates",
            (*const f64, usize),
            (x.as_ptr(), x.len())
        )
    }
    pub fn states(&mut self, n: usize) -> Vec<f64> {
        let mut x = vec![0.0; n];
        assert_eq!(
            call!(
                self,
                "fmi2GetContinuousStates",
                (*mut f64, usize),
                (x.as_mut_ptr(), n)
            ),
            OK
        );
        x
    }
    pub fn derivatives(&mut self, n: usize) -> Result<Vec<f64>, Status> {
        let mut dx = vec![0.0; n];
        let s = call!(
            self,
            "fmi2GetDerivatives",
            (*mut f64, usize),
            (dx.as_mut_ptr(), n)
        );
        if s == OK {
            Ok(dx)
        } else {
            Err(s)
        }
    }
    pub fn event_indicators(&mut self, n: usize) -> Vec<f64> {
        let mut z = vec![0.0; n];
        assert_eq!(
            call!(
                self,
                "fmi2GetEventIndicators",
                (*mut f64, usize),
                (z.as_mut_ptr(), n)
            ),
            OK
        );
        z
    }
    pub fn do_step(&mut self, t: f64, h: f64) -> Status {
        call!(self, "fmi2DoStep", (f64, f64, c_int), (t, h, 1))
    }
    pub fn get_state(&mut self) -> *mut c_void {
        let mut s: *mut c_void = std::ptr::null_mut();
        assert_eq!(
            call!(self, "fmi2GetFMUstate", (*mut *mut c_void), (&mut s)),
            OK
        );
        s
    }
    pub fn set_state(&mut self, s: *mut c_void) -> Status {
        call!(self, "fmi2SetFMUstate", (*mut c_void), (s))
    }
    pub fn free_state(&mut self, mut s: *mut c_void) {
        assert_eq!(
            call!(self, "fmi2FreeFMUstate", (*mut *mut c_void), (&mut s)),
            OK
        );
    }
    pub fn serialize(&mut self, s: *mut c_void) -> Vec<u8> {
        let mut n = 0usize;
        assert_eq!(
            call!(
                self,
                "fmi2SerializedFMUstateSize",
                (*mut c_void, *mut usize),
                (s, &mut n)
            ),
            OK
        );
        let mut v = vec![0u8; n];
        assert_eq!(
            call!(
                self,
                "fmi2SerializeFMUstate",
                (*mut c_void, *mut u8, usize),
                (s, v.as_mut_ptr(), n)
            ),
            OK
        );
        v
    }
    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<*mut c_void, Status> {
        let mut s: *mut c_void = std::ptr::null_mut();
        let st = call!(
            self,
            "fmi2DeSerializeFMUstate",
            (*const u8, usize, *mut *mut c_void),
            (bytes.as_ptr(), bytes.len(), &mut s)
        );
        if st == OK {
            Ok(s)
        } else {
            Err(st)
        }
    }
    pub fn reset(&mut self) -> Status {
        call!(self, "fmi2Reset", (), ())
    }
    pub fn terminate(&mut self) -> Status {
        call!(self, "fmi2Terminate", (), ())
    }
    /// Call a function that takes only the instance (for the refusals).
    pub fn call0(&mut self, name: &str) -> Status {
        type F = unsafe extern "C" fn(*mut c_void) -> Status;
        // SAFETY: names of fmi2 functions whose only argument is the instance.
        unsafe {
            let f: F = std::mem::transmute(self.bin.sym(name));
            f(self.c)
        }
    }
    pub fn get_integer(&mut self, vr: &[u32]) -> Result<Vec<i32>, Status> {
        let mut v = vec![0; vr.len()];
        let s = call!(
            self,
            "fmi2GetInteger",
            (*const u32, usize, *mut i32),
            (vr.as_ptr(), vr.len(), v.as_mut_ptr())
        );
        if s == OK {
            Ok(v)
        } else {
            Err(s)
        }
    }
    pub fn set_integer(&mut self, vr: &[u32], v: &[i32]) -> Status {
        call!(
            self,
            "fmi2SetInteger",
            (*const u32, usize, *const i32),
            (vr.as_ptr(), vr.len(), v.as_ptr())
        )
    }
    pub fn set_boolean(&mut self, vr: &[u32], v: &[i32]) -> Status {
        call!(
            self,
            "fmi2SetBoolean",
            (*const u32, usize, *const i32),
            (vr.as_ptr(), vr.len(), v.as_ptr())
        )
    }
    pub fn directional_derivative(&mut self) -> Status {
        match self.directional(&[0], &[0], &[1.0]) {
            Ok(_) => 0,
            Err(s) => s,
        }
    }
    /// `fmi2GetDirectionalDerivative`: `J[unknown, known]·dv`.
    pub fn directional(
        &mut self,
        unknown: &[u32],
        known: &[u32],
        dv: &[f64],
    ) -> Result<Vec<f64>, Status> {
        let mut out = vec![0.0f64; unknown.len()];
        let status = call!(
            self,
            "fmi2GetDirectionalDerivative",
            (*const u32, usize, *const u32, usize, *const f64, *mut f64),
            (
                unknown.as_ptr(),
                unknown.len(),
                known.as_ptr(),
                known.len(),
                dv.as_ptr(),
                out.as_mut_ptr()
            )
        );
        if status == 0 {
            Ok(out)
        } else {
            Err(status)
        }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        type F = unsafe extern "C" fn(*mut c_void);
        // SAFETY: fmi2FreeInstance on the instance this owns.
        unsafe {
            let f: F = std::mem::transmute(self.bin.sym("fmi2FreeInstance"));
            f(self.c);
        }
    }
}

/// The messages instance `name` logged since the last call.
pub fn take_log(name: &str) -> Vec<String> {
    let mut log = LOG.lock().unwrap();
    let tag = format!("] {name} ");
    let (mine, others): (Vec<String>, Vec<String>) = log.drain(..).partition(|m| m.contains(&tag));
    *log = others;
    mine
}
