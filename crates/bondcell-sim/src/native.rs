//! Native evaluation: expression DAGs written out as C, compiled by the
//! system C compiler into a shared object, and called through `dlopen`.
//!
//! A [`NativeModule`] collects functions over one variable layout (the
//! variables split into three argument slices `x`, `u`, `w`, so that a plant
//! passes its states, held inputs and `[t, tears…]` without copying them
//! into a register file) and builds them into one library: one compiler run
//! per plant. Each function becomes
//!
//! ```c
//! void bc_fK(const double *restrict x, const double *restrict u,
//!            const double *restrict w, double *restrict out);
//! ```
//!
//! straight-line code with one `const double` per DAG node, the compiler
//! allocating registers. The results are those of the interpreter
//! ([`Tape`](crate::Tape)) bit for bit for the IEEE basic operations (+ − ×
//! ÷ sqrt, comparisons, `min`/`max`/`sign`/`abs`/`if`, tables, integer
//! powers, and `tanh`, which both take from [`math`](crate::math) rather
//! than libm) and come from the same libm for the others: the flags keep
//! IEEE semantics (`-fno-math-errno`, `-ffp-contract=off`, never
//! `-ffast-math`).
//!
//! The same module also builds without a C compiler:
//! [`NativeModule::build_jit`] compiles its functions in process with
//! Cranelift (feature `jit`, on by default; see `crate::jit`), into
//! [`NativeFn`]s with the same prototype and the interpreter's bits;
//! [`NativeLibrary::kind`] and [`NativeFn::kind`] say which compiler made
//! them.
//!
//! Libraries are cached by a hash of their C source in
//! [`NativeOptions::resolved_cache_dir`]: a build whose source is already
//! there (the `.c` beside the `.so` is compared byte for byte) loads the
//! library without running the compiler. Libraries are compiled under a
//! temporary name and renamed into place, so a crash never leaves a
//! half-written one.
//!
//! ```
//! use bondcell_expr::{ExprPool, SymbolKind};
//! use bondcell_sim::{NativeFn, NativeOptions};
//!
//! let mut pool = ExprPool::new();
//! let e = pool.parse_in("x*x + sin(y)", &mut bondcell_expr::AutoSymbols(SymbolKind::State)).unwrap();
//! let vars = [pool.find_symbol("x").unwrap(), pool.find_symbol("y").unwrap()];
//! let options = NativeOptions::new().cache_dir(std::env::temp_dir().join("bondcell-doc"));
//! match NativeFn::compile(&pool, &vars, &[e], &options) {
//!     Ok(f) => {
//!         let mut out = [0.0];
//!         f.eval(&[3.0, 0.0], &mut out);
//!         assert_eq!(out[0], 9.0);
//!     }
//!     // No C compiler here: the interpreter remains.
//!     Err(e) => eprintln!("{e}"),
//! }
//! ```

pub(crate) mod codegen;
#[cfg(unix)]
mod dl;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use bondcell_expr::{ExprId, ExprPool, Symbol};

#[cfg(unix)]
use dl::{Kernel, Library};

/// Flags of every compilation: optimised, position-independent, IEEE
/// arithmetic kept (no FMA contraction, no fast-math), C99.
pub const BASE_FLAGS: [&str; 6] = [
    "-std=c99",
    "-O2",
    "-fPIC",
    "-shared",
    "-fno-math-errno",
    "-ffp-contract=off",
];

/// Environment variable naming the C compiler (before `CC`; default `cc`).
pub const COMPILER_ENV: &str = "BONDCELL_CC";

/// Environment variable naming the cache directory.
pub const CACHE_ENV: &str = "BONDCELL_NATIVE_CACHE";

static COMPILER_RUNS: AtomicU64 = AtomicU64::new(0);
static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// How many times this process has run the C compiler (cache hits do not
/// count).
pub fn compiler_runs() -> u64 {
    COMPILER_RUNS.load(Ordering::Relaxed)
}

/// Why native code could not be had. The plant falls back to the
/// interpreter on any of these ([`Plant::native_error`](crate::Plant::native_error)).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum NativeError {
    /// The compiler cannot be run.
    #[error("no C compiler: cannot run `{compiler}` ({reason}); install gcc or clang, or name one with {COMPILER_ENV} or NativeOptions::compiler")]
    NoCompiler {
        /// The program tried.
        compiler: String,
        /// Why it could not be started.
        reason: String,
    },
    /// The compiler ran and failed.
    #[error("`{command}` failed ({status}):\n{stderr}")]
    CompileFailed {
        /// The command line.
        command: String,
        /// Its exit status.
        status: String,
        /// What it printed on standard error.
        stderr: String,
    },
    /// The library was built but cannot be loaded or does not match its
    /// source.
    #[error("cannot load the native library `{path}`: {reason}")]
    LoadFailed {
        /// The shared object.
        path: String,
        /// The dynamic loader's message.
        reason: String,
    },
    /// No cache directory can be written (the configured one, then the
    /// temporary directory).
    #[error("cannot write `{path}`: {reason}")]
    Io {
        /// The file.
        path: String,
        /// The reason.
        reason: String,
    },
    /// Loading shared objects is not implemented on this platform.
    #[error("native code needs dlopen (Linux and other Unix systems); this platform has none")]
    Unsupported,
    /// Cranelift could not compile the functions.
    #[error("the JIT failed: {reason}")]
    JitFailed {
        /// Cranelift's message.
        reason: String,
    },
    /// This build has no JIT (the `jit` feature of `bondcell-sim` is off).
    #[error("this build has no JIT (bondcell-sim's feature `jit` is off)")]
    JitUnavailable,
}

/// Where and how native code is built.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct NativeOptions {
    compiler: Option<PathBuf>,
    cache_dir: Option<PathBuf>,
    flags: Vec<String>,
}

impl NativeOptions {
    /// The defaults: the compiler of `BONDCELL_CC`, `CC` or `cc`, the
    /// cache of [`NativeOptions::resolved_cache_dir`].
    pub fn new() -> Self {
        Self::default()
    }

    /// Use this C compiler (a gcc- or clang-compatible driver).
    pub fn compiler(mut self, program: impl Into<PathBuf>) -> Self {
        self.compiler = Some(program.into());
        self
    }

    /// Keep libraries in this directory.
    pub fn cache_dir(mut self, dir: impl Into<PathBuf>) -> Self {
        self.cache_dir = Some(dir.into());
        self
    }

    /// Pass an extra flag to the compiler, after [`BASE_FLAGS`]
    /// (`-march=native`, say: the cache key includes it). Flags that change
    /// arithmetic (`-ffast-math`) break the equality with the interpreter.
    pub fn flag(mut self, flag: impl Into<String>) -> Self {
        self.flags.push(flag.into());
        self
    }

    /// The compiler: the one set, else `$BONDCELL_CC`, else `$CC`, else
    /// `cc`.
    pub fn resolved_compiler(&self) -> PathBuf {
        if let Some(c) = &self.compiler {
            return c.clone();
        }
        for var in [COMPILER_ENV, "CC"] {
            if let Some(v) = std::env::var_os(var).filter(|v| !v.is_empty()) {
                return PathBuf::from(v);
            }
        }
        PathBuf::from("cc")
    }

    /// The cache directory: the one set, else `$BONDCELL_NATIVE_CACHE`,
    /// else `$XDG_CACHE_HOME/bondcell/native`, else
    /// `~/.cache/bondcell/native`, else `bondcell-native` in the temporary
    /// directory (which is also the fallback when the first cannot be
    /// written).
    pub fn resolved_cache_dir(&self) -> PathBuf {
        if let Some(d) = &self.cache_dir {
            return d.clone();
        }
        let env = |v: &str| std::env::var_os(v).filter(|v| !v.is_empty());
        if let Some(d) = env(CACHE_ENV) {
            return PathBuf::from(d);
        }
        if let Some(d) = env("XDG_CACHE_HOME") {
            return Path::new(&d).join("bondcell").join("native");
        }
        if let Some(h) = env("HOME") {
            return Path::new(&h).join(".cache").join("bondcell").join("native");
        }
        temp_cache_dir()
    }
}

fn temp_cache_dir() -> PathBuf {
    std::env::temp_dir().join("bondcell-native")
}

/// FNV-1a, 64 bits: a cache key, not a security boundary (a hit is
/// confirmed by comparing the whole source).
fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Functions over one variable layout, to be compiled into one library
/// (C through the system compiler, [`NativeModule::build`], or in process
/// by the JIT, [`NativeModule::build_jit`]).
pub struct NativeModule<'p> {
    pool: &'p ExprPool,
    vars: Vec<Symbol>,
    sizes: [usize; 3],
    functions: Vec<Vec<ExprId>>,
}

impl std::fmt::Debug for NativeModule<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NativeModule")
            .field("sizes", &self.sizes)
            .field(
                "outputs",
                &self.functions.iter().map(Vec::len).collect::<Vec<_>>(),
            )
            .finish()
    }
}

impl<'p> NativeModule<'p> {
    /// Functions of `vars`, passed as three slices of `sizes[0]`,
    /// `sizes[1]` and `sizes[2]` values (`vars` in that order). A symbol
    /// reached that is not in `vars` reads as NaN, as in [`Tape`](crate::Tape).
    ///
    /// # Panics
    /// If the sizes do not add up to `vars.len()`.
    pub fn new(pool: &'p ExprPool, vars: &[Symbol], sizes: [usize; 3]) -> NativeModule<'p> {
        assert_eq!(
            sizes.iter().sum::<usize>(),
            vars.len(),
            "the three argument slices must hold every variable"
        );
        NativeModule {
            pool,
            vars: vars.to_vec(),
            sizes,
            functions: Vec::new(),
        }
    }

    /// Add a function computing `roots`; returns its index in the built
    /// [`NativeLibrary`].
    pub fn add(&mut self, roots: &[ExprId]) -> usize {
        self.functions.push(roots.to_vec());
        self.functions.len() - 1
    }

    /// The meta record: its own length, the codegen version, the source
    /// key, the number of functions, then per function its three input
    /// lengths and its output count.
    fn meta(&self, key: u64) -> Vec<u64> {
        let mut m = vec![
            0,
            codegen::CODEGEN_VERSION,
            key,
            self.functions.len() as u64,
        ];
        for f in &self.functions {
            m.extend(self.sizes.iter().map(|&s| s as u64));
            m.push(f.len() as u64);
        }
        m[0] = m.len() as u64;
        m
    }

    /// The C source as it would be compiled with `options`, and its meta
    /// record.
    fn source_and_meta(&self, options: &NativeOptions) -> (String, Vec<u64>) {
        let compiler = options.resolved_compiler();
        let mut flags: Vec<&str> = BASE_FLAGS.to_vec();
        flags.extend(options.flags.iter().map(String::as_str));
        let header = format!(
            "/* bondcell native kernels, codegen {}: generated, do not edit.\n * {} {} -o LIB SOURCE -lm\n */\n",
            codegen::CODEGEN_VERSION,
            compiler.display().to_string().replace("*/", "* /"),
            flags.join(" ").replace("*/", "* /"),
        );
        let mut module = codegen::Module::new(self.pool, &self.vars, self.sizes);
        for (k, roots) in self.functions.iter().enumerate() {
            module.function(&format!("bc_f{k}"), roots);
        }
        let mut source = module.finish(&header);
        let key = fnv1a64(source.as_bytes());
        let meta = self.meta(key);
        source.push_str(&format!(
            "const uint64_t bc_meta[{}] = {{{}}};\n",
            meta.len(),
            meta.iter()
                .map(|v| format!("{v}u"))
                .collect::<Vec<_>>()
                .join(", ")
        ));
        (source, meta)
    }

    /// The C source (with the default options' compiler line).
    pub fn source(&self) -> String {
        self.source_and_meta(&NativeOptions::new()).0
    }

    /// Compile (or find in the cache) and load.
    pub fn build(&self, options: &NativeOptions) -> Result<NativeLibrary, NativeError> {
        let (source, meta) = self.source_and_meta(options);
        let key = meta[2];
        let configured = options.resolved_cache_dir();
        let mut dirs = vec![configured.clone()];
        if configured != temp_cache_dir() {
            dirs.push(temp_cache_dir());
        }
        let mut last_io = None;
        for dir in dirs {
            match self.build_in(&dir, key, &source, &meta, options) {
                Err(e @ NativeError::Io { .. }) => last_io = Some(e),
                other => return other,
            }
        }
        Err(last_io.unwrap_or(NativeError::Unsupported))
    }

    fn build_in(
        &self,
        dir: &Path,
        key: u64,
        source: &str,
        meta: &[u64],
        options: &NativeOptions,
    ) -> Result<NativeLibrary, NativeError> {
        let io = |path: &Path, e: std::io::Error| NativeError::Io {
            path: path.display().to_string(),
            reason: e.to_string(),
        };
        let dir = if dir.is_absolute() {
            dir.to_path_buf()
        } else {
            std::env::current_dir().map_err(|e| io(dir, e))?.join(dir)
        };
        let stem = format!("bc_{key:016x}");
        let so = dir.join(format!("{stem}.so"));
        let c = dir.join(format!("{stem}.c"));
        if so.is_file() && std::fs::read(&c).is_ok_and(|s| s == source.as_bytes()) {
            if let Ok(lib) = self.load(&so, meta, false) {
                return Ok(lib);
            }
            // A library that does not match its source: rebuild it.
        }
        if !cfg!(unix) {
            return Err(NativeError::Unsupported);
        }
        std::fs::create_dir_all(&dir).map_err(|e| io(&dir, e))?;
        let tag = format!(
            "{}.{}",
            std::process::id(),
            TEMP_COUNTER.fetch_add(1, Ordering::Relaxed)
        );
        // The source first (its name is what the compiler's messages cite),
        // written whole under a temporary name, then renamed.
        let c_tmp = dir.join(format!("{stem}.{tag}.c.tmp"));
        std::fs::write(&c_tmp, source).map_err(|e| io(&c_tmp, e))?;
        std::fs::rename(&c_tmp, &c).map_err(|e| {
            let _ = std::fs::remove_file(&c_tmp);
            io(&c, e)
        })?;
        let so_tmp = dir.join(format!("{stem}.{tag}.so.tmp"));
        let compiler = options.resolved_compiler();
        let mut cmd = Command::new(&compiler);
        cmd.args(BASE_FLAGS)
            .args(&options.flags)
            .arg("-o")
            .arg(&so_tmp)
            .arg(&c)
            .arg("-lm");
        let command = format!("{cmd:?}").replace('"', "");
        COMPILER_RUNS.fetch_add(1, Ordering::Relaxed);
        let out = cmd.output().map_err(|e| NativeError::NoCompiler {
            compiler: compiler.display().to_string(),
            reason: e.to_string(),
        })?;
        if !out.status.success() {
            let _ = std::fs::remove_file(&so_tmp);
            return Err(NativeError::CompileFailed {
                command,
                status: out.status.to_string(),
                stderr: String::from_utf8_lossy(&out.stderr).trim_end().to_string(),
            });
        }
        std::fs::rename(&so_tmp, &so).map_err(|e| {
            let _ = std::fs::remove_file(&so_tmp);
            io(&so, e)
        })?;
        self.load(&so, meta, true)
    }

    #[cfg(unix)]
    fn load(&self, so: &Path, meta: &[u64], compiled: bool) -> Result<NativeLibrary, NativeError> {
        let failed = |reason: String| NativeError::LoadFailed {
            path: so.display().to_string(),
            reason,
        };
        let lib = Arc::new(Library::open(so).map_err(failed)?);
        let found = lib.meta(meta.len()).map_err(failed)?;
        if found != meta {
            return Err(failed(
                "its meta record does not match the source it was built from".into(),
            ));
        }
        let functions = self
            .functions
            .iter()
            .enumerate()
            .map(|(k, roots)| {
                Kernel::new(&lib, &format!("bc_f{k}"), self.sizes, roots.len()).map(|kernel| {
                    NativeFn {
                        kernel: Compiled::C(kernel),
                        index: k,
                    }
                })
            })
            .collect::<Result<Vec<_>, String>>()
            .map_err(failed)?;
        Ok(NativeLibrary {
            functions,
            path: so.to_path_buf(),
            compiled,
            kind: NativeKind::C,
            _lib: Some(lib),
        })
    }

    #[cfg(not(unix))]
    fn load(&self, _: &Path, _: &[u64], _: bool) -> Result<NativeLibrary, NativeError> {
        Err(NativeError::Unsupported)
    }

    /// Compile in process with Cranelift ([`jit`](crate::jit)): no C
    /// compiler, no files, the interpreter's results bit for bit. Without
    /// the `jit` feature, [`NativeError::JitUnavailable`].
    pub fn build_jit(&self) -> Result<NativeLibrary, NativeError> {
        #[cfg(feature = "jit")]
        {
            let lib = crate::jit::build(self.pool, &self.vars, self.sizes, &self.functions)
                .map_err(|reason| NativeError::JitFailed { reason })?;
            Ok(NativeLibrary {
                functions: lib
                    .kernels
                    .into_iter()
                    .enumerate()
                    .map(|(index, k)| NativeFn {
                        kernel: Compiled::Jit(k),
                        index,
                    })
                    .collect(),
                path: PathBuf::new(),
                compiled: true,
                kind: NativeKind::Jit,
                #[cfg(unix)]
                _lib: None,
            })
        }
        #[cfg(not(feature = "jit"))]
        {
            Err(NativeError::JitUnavailable)
        }
    }
}

/// Which compiler made a [`NativeLibrary`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum NativeKind {
    /// C, compiled by the system's C compiler and loaded with `dlopen`.
    C,
    /// Compiled in process by Cranelift (feature `jit`).
    Jit,
}

/// A loaded library of native functions.
#[derive(Clone)]
pub struct NativeLibrary {
    functions: Vec<NativeFn>,
    path: PathBuf,
    compiled: bool,
    kind: NativeKind,
    #[cfg(unix)]
    _lib: Option<Arc<Library>>,
}

impl std::fmt::Debug for NativeLibrary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NativeLibrary")
            .field("path", &self.path)
            .field("functions", &self.functions.len())
            .field("compiled", &self.compiled)
            .field("kind", &self.kind)
            .finish()
    }
}

impl NativeLibrary {
    /// Function `k`, in the order of [`NativeModule::add`].
    pub fn function(&self, k: usize) -> &NativeFn {
        &self.functions[k]
    }

    /// The shared object (empty for JIT code, which has no file).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// True when this build ran the compiler, false when it reused the
    /// cache (JIT code is always compiled).
    pub fn compiled(&self) -> bool {
        self.compiled
    }

    /// C through the system compiler, or the JIT.
    pub fn kind(&self) -> NativeKind {
        self.kind
    }
}

/// One compiled function; it keeps its library (or JIT code) loaded.
#[derive(Clone)]
pub struct NativeFn {
    kernel: Compiled,
    index: usize,
}

/// The machine code behind a [`NativeFn`].
#[derive(Clone)]
enum Compiled {
    #[cfg(unix)]
    C(Kernel),
    #[cfg(feature = "jit")]
    Jit(crate::jit::Kernel),
}

impl std::fmt::Debug for NativeFn {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "NativeFn(bc_f{}, {:?})", self.index, self.kind())
    }
}

impl NativeFn {
    /// Compile `roots` as functions of `vars`, like
    /// [`Tape::compile`](crate::Tape::compile), into a library of its own.
    pub fn compile(
        pool: &ExprPool,
        vars: &[Symbol],
        roots: &[ExprId],
        options: &NativeOptions,
    ) -> Result<NativeFn, NativeError> {
        let mut m = NativeModule::new(pool, vars, [vars.len(), 0, 0]);
        let k = m.add(roots);
        Ok(m.build(options)?.function(k).clone())
    }

    /// [`NativeFn::compile`] with the JIT instead of the C compiler.
    pub fn compile_jit(
        pool: &ExprPool,
        vars: &[Symbol],
        roots: &[ExprId],
    ) -> Result<NativeFn, NativeError> {
        let mut m = NativeModule::new(pool, vars, [vars.len(), 0, 0]);
        let k = m.add(roots);
        Ok(m.build_jit()?.function(k).clone())
    }

    /// C through the system compiler, or the JIT.
    pub fn kind(&self) -> NativeKind {
        match &self.kernel {
            #[cfg(unix)]
            Compiled::C(_) => NativeKind::C,
            #[cfg(feature = "jit")]
            Compiled::Jit(_) => NativeKind::Jit,
        }
    }

    /// `out = f(vars)` for a function whose variables all come in one
    /// slice (as [`NativeFn::compile`] makes them).
    ///
    /// # Panics
    /// If the function takes three slices, or a length is wrong.
    #[inline]
    pub fn eval(&self, vars: &[f64], out: &mut [f64]) {
        self.eval3(vars, &[], &[], out);
    }

    /// `out = f(x, u, w)`, the three slices of the module's layout.
    ///
    /// # Panics
    /// If a length differs from the layout or the output count.
    #[inline]
    pub fn eval3(&self, x: &[f64], u: &[f64], w: &[f64], out: &mut [f64]) {
        match &self.kernel {
            #[cfg(unix)]
            Compiled::C(k) => k.call(x, u, w, out),
            #[cfg(feature = "jit")]
            Compiled::Jit(k) => k.call(x, u, w, out),
        }
    }
}
