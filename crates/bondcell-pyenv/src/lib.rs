//! Real peers for the tests: pinned Python packages (FMPy, FASTSim) in a
//! virtual environment that the first test run creates under the cargo
//! target directory (`target/<name>-venv`) and later runs reuse.
//!
//! - [`Peer::require`] gives the environment, installing it if needed
//!   (`python3 -m venv`, then `pip install PACKAGE==VERSION` from PyPI);
//!   when that fails (no network, no `python3`, no `venv` module) it
//!   **panics** with the reason and what to do — a test that needs the
//!   peer fails, it does not pass silently — unless the peer's skip
//!   variable (`BONDCELL_SKIP_FMPY=1`, `BONDCELL_SKIP_FASTSIM=1`) is set,
//!   which prints a warning and returns `None`.
//! - The peer's venv variable (`BONDCELL_FMPY_VENV`, …) names another
//!   environment (one with the pinned package already in it is used as
//!   is); `BONDCELL_PYTHON` another interpreter to create it with.
//! - Concurrent test binaries wait on a lock directory while one of them
//!   installs; an environment counts as ready only once a marker file
//!   naming the pinned version is written after a successful install.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant, SystemTime};

/// Names the Python interpreter that creates the environments.
pub const PYTHON_ENV: &str = "BONDCELL_PYTHON";

/// A pinned Python package that tests run beside bondcell.
#[derive(Clone, Copy, Debug)]
pub struct Peer {
    /// Its name on PyPI (`fmpy`, `fastsim`).
    pub package: &'static str,
    /// The module that imports it and has `__version__`.
    pub module: &'static str,
    /// The pinned version.
    pub version: &'static str,
    /// Set to `1` to skip the tests that need it (with a warning).
    pub skip_env: &'static str,
    /// Names another environment to use or create.
    pub venv_env: &'static str,
}

/// A ready environment.
#[derive(Clone, Debug)]
pub struct PythonEnv {
    /// Its interpreter.
    pub python: PathBuf,
    /// Its directory.
    pub venv: PathBuf,
    /// How long the install took, when this call installed it.
    pub installed_in: Option<Duration>,
}

/// The cargo target directory of the running executable (a test binary
/// lives in `target/<profile>/deps/`): `CARGO_TARGET_DIR` when set, else
/// the nearest ancestor holding `CACHEDIR.TAG` (which cargo writes at the
/// root of every target directory), else three levels up.
pub fn target_dir() -> PathBuf {
    if let Some(d) = std::env::var_os("CARGO_TARGET_DIR").filter(|d| !d.is_empty()) {
        let d = PathBuf::from(d);
        return if d.is_absolute() {
            d
        } else {
            std::env::current_dir().map(|c| c.join(&d)).unwrap_or(d)
        };
    }
    let exe = std::env::current_exe().unwrap_or_default();
    if let Some(d) = exe
        .ancestors()
        .skip(1)
        .find(|p| p.join("CACHEDIR.TAG").is_file())
    {
        return d.to_path_buf();
    }
    exe.ancestors()
        .nth(3)
        .map(Path::to_path_buf)
        .unwrap_or_else(std::env::temp_dir)
}

fn python_of(venv: &Path) -> PathBuf {
    venv.join("bin").join("python")
}

impl Peer {
    /// `package==version`, as pip takes it.
    pub fn pin(&self) -> String {
        format!("{}=={}", self.package, self.version)
    }

    /// Where the environment is: the peer's venv variable, else
    /// `<target>/<package>-venv`.
    pub fn venv_dir(&self) -> PathBuf {
        std::env::var_os(self.venv_env)
            .filter(|d| !d.is_empty())
            .map(PathBuf::from)
            .unwrap_or_else(|| target_dir().join(format!("{}-venv", self.package)))
    }

    fn marker(&self, venv: &Path) -> PathBuf {
        venv.join(format!("bondcell-{}-ready", self.package))
    }

    fn has_pinned(&self, python: &Path) -> bool {
        let probe = format!(
            "import {m}, sys; sys.stdout.write({m}.__version__)",
            m = self.module
        );
        Command::new(python)
            .args(["-c", &probe])
            .output()
            .is_ok_and(|o| {
                o.status.success() && String::from_utf8_lossy(&o.stdout).trim() == self.version
            })
    }

    fn ready(&self, venv: &Path) -> bool {
        std::fs::read_to_string(self.marker(venv)).is_ok_and(|m| m.trim() == self.pin())
            && python_of(venv).is_file()
    }

    fn found(venv: PathBuf, installed_in: Option<Duration>) -> PythonEnv {
        PythonEnv {
            python: python_of(&venv),
            venv,
            installed_in,
        }
    }

    /// The environment, installed now if needed. The error says why it
    /// cannot be had, and what to do.
    pub fn ensure(&self) -> Result<PythonEnv, String> {
        let venv = self.venv_dir();
        if self.ready(&venv) {
            return Ok(Self::found(venv, None));
        }
        // A user's own environment that already has the pinned package.
        if std::env::var_os(self.venv_env).is_some() && self.has_pinned(&python_of(&venv)) {
            let _ = std::fs::write(self.marker(&venv), format!("{}\n", self.pin()));
            return Ok(Self::found(venv, None));
        }
        let parent = venv.parent().unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create `{}`: {e}", parent.display()))?;
        let mut lock_name = venv.as_os_str().to_owned();
        lock_name.push(".lock");
        let _lock = lock(Path::new(&lock_name))?;
        if self.ready(&venv) {
            // Another test installed it while this one waited.
            return Ok(Self::found(venv, None));
        }
        let start = Instant::now();
        self.install(&venv)?;
        let took = start.elapsed();
        eprintln!(
            "installed {} into {} in {:.1} s (cached for later runs)",
            self.pin(),
            venv.display(),
            took.as_secs_f64()
        );
        Ok(Self::found(venv, Some(took)))
    }

    fn install(&self, venv: &Path) -> Result<(), String> {
        let _ = std::fs::remove_dir_all(venv);
        let python = std::env::var_os(PYTHON_ENV)
            .filter(|p| !p.is_empty())
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("python3"));
        run(
            Command::new(&python).arg("-m").arg("venv").arg(venv),
            &format!("creating the virtual environment `{}`", venv.display()),
        )
        .map_err(|e| {
            format!("{e}\n(on Debian/Ubuntu the venv module is the package python3-venv)")
        })?;
        run(
            Command::new(python_of(venv)).args([
                "-m",
                "pip",
                "install",
                "--disable-pip-version-check",
                "--no-input",
                "--retries",
                "2",
                "--timeout",
                "30",
                &self.pin(),
            ]),
            &format!(
                "installing {} from PyPI into `{}`",
                self.pin(),
                venv.display()
            ),
        )?;
        if !self.has_pinned(&python_of(venv)) {
            return Err(format!(
                "{} was installed into `{}` but does not import",
                self.pin(),
                venv.display()
            ));
        }
        std::fs::write(self.marker(venv), format!("{}\n", self.pin()))
            .map_err(|e| format!("cannot write the marker in `{}`: {e}", venv.display()))
    }

    /// The environment for test `test`, or `None` (with a warning) when
    /// the peer's skip variable is `1`.
    ///
    /// # Panics
    /// When the environment cannot be had and the variable is not set:
    /// the message says why and how to fix or skip.
    pub fn require(&self, test: &str) -> Option<PythonEnv> {
        if std::env::var(self.skip_env).is_ok_and(|v| v == "1") {
            eprintln!(
                "warning: {test}: skipped, {}=1: not checked against {}",
                self.skip_env,
                self.pin()
            );
            return None;
        }
        match self.ensure() {
            Ok(env) => Some(env),
            Err(e) => panic!(
                "{test}: needs {pin} in a Python virtual environment, which cannot be had:\n{e}\n\n\
                 The test installs it by itself from PyPI (python3 -m venv, pip install {pin}) \
                 into {dir}. Connect to PyPI, or set {venv} to an environment that has {pin}, \
                 or set {skip}=1 to skip these checks (with a warning).",
                pin = self.pin(),
                dir = self.venv_dir().display(),
                venv = self.venv_env,
                skip = self.skip_env,
            ),
        }
    }
}

/// Removes the lock directory when dropped.
struct Lock(PathBuf);

impl Drop for Lock {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir(&self.0);
    }
}

fn lock(path: &Path) -> Result<Lock, String> {
    let start = Instant::now();
    loop {
        match std::fs::create_dir(path) {
            Ok(()) => return Ok(Lock(path.to_path_buf())),
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                // A lock older than 20 minutes is left by a killed run.
                let stale = std::fs::metadata(path)
                    .and_then(|m| m.modified())
                    .ok()
                    .and_then(|t| SystemTime::now().duration_since(t).ok())
                    .is_some_and(|age| age > Duration::from_secs(1200));
                if stale {
                    let _ = std::fs::remove_dir(path);
                    continue;
                }
                if start.elapsed() > Duration::from_secs(900) {
                    return Err(format!(
                        "waited 15 minutes for `{}` (another test installing); remove it if no test is running",
                        path.display()
                    ));
                }
                std::thread::sleep(Duration::from_millis(250));
            }
            Err(e) => return Err(format!("cannot create `{}`: {e}", path.display())),
        }
    }
}

fn run(cmd: &mut Command, what: &str) -> Result<(), String> {
    let out = cmd
        .output()
        .map_err(|e| format!("{what}: cannot run `{:?}`: {e}", cmd.get_program()))?;
    if out.status.success() {
        return Ok(());
    }
    let err = String::from_utf8_lossy(&out.stderr);
    let tail: Vec<&str> = err.lines().rev().take(12).collect();
    Err(format!(
        "{what} failed ({}):\n{}",
        out.status,
        tail.into_iter().rev().collect::<Vec<_>>().join("\n")
    ))
}

/// A CSV with a header row, as the peers' scripts (and `bondcell
/// simulate`) write it: column names and rows of numbers.
pub fn read_csv(path: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>), String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<String> = lines
        .next()
        .ok_or_else(|| format!("{}: empty", path.display()))?
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| {
                    v.trim()
                        .parse::<f64>()
                        .map_err(|_| format!("{}: `{v}` is not a number", path.display()))
                })
                .collect::<Result<Vec<f64>, String>>()
        })
        .collect::<Result<Vec<_>, String>>()?;
    Ok((header, rows))
}

/// A virtual environment of several pinned packages (the Python package's
/// test tools), made like a [`Peer`]'s: under the target directory, on
/// first use, locked, ready once its marker names every pin.
#[derive(Clone, Copy, Debug)]
pub struct Toolset {
    /// Its directory's name under the target directory.
    pub name: &'static str,
    /// `package==version` pins, as pip takes them.
    pub pins: &'static [&'static str],
    /// Set to `1` to skip the tests that need it (with a warning).
    pub skip_env: &'static str,
}

impl Toolset {
    /// `<target>/<name>`.
    pub fn venv_dir(&self) -> PathBuf {
        target_dir().join(self.name)
    }

    fn marker_text(&self) -> String {
        format!("{}\n", self.pins.join("\n"))
    }

    fn marker(venv: &Path) -> PathBuf {
        venv.join("bondcell-toolset-ready")
    }

    /// The environment, made now if needed; the error says why it cannot
    /// be had.
    pub fn ensure(&self) -> Result<PythonEnv, String> {
        let venv = self.venv_dir();
        let ready = |v: &Path| {
            std::fs::read_to_string(Self::marker(v)).is_ok_and(|m| m == self.marker_text())
                && python_of(v).is_file()
        };
        if ready(&venv) {
            return Ok(Peer::found(venv, None));
        }
        let parent = venv.parent().unwrap_or(Path::new("."));
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("cannot create `{}`: {e}", parent.display()))?;
        let mut lock_name = venv.as_os_str().to_owned();
        lock_name.push(".lock");
        let _lock = lock(Path::new(&lock_name))?;
        if ready(&venv) {
            return Ok(Peer::found(venv, None));
        }
        let start = Instant::now();
        let _ = std::fs::remove_dir_all(&venv);
        let python = std::env::var_os(PYTHON_ENV)
            .filter(|p| !p.is_empty())
            .map(PathBuf::from)
            .unwrap_or_else(|| PathBuf::from("python3"));
        run(
            Command::new(&python).arg("-m").arg("venv").arg(&venv),
            &format!("creating the virtual environment `{}`", venv.display()),
        )?;
        run(
            Command::new(python_of(&venv))
                .args([
                    "-m",
                    "pip",
                    "install",
                    "--disable-pip-version-check",
                    "--no-input",
                    "--retries",
                    "2",
                    "--timeout",
                    "30",
                ])
                .args(self.pins),
            &format!(
                "installing {} into `{}`",
                self.pins.join(" "),
                venv.display()
            ),
        )?;
        std::fs::write(Self::marker(&venv), self.marker_text())
            .map_err(|e| format!("cannot write the marker in `{}`: {e}", venv.display()))?;
        let took = start.elapsed();
        eprintln!(
            "installed {} into {} in {:.1} s (cached for later runs)",
            self.pins.join(" "),
            venv.display(),
            took.as_secs_f64()
        );
        Ok(Peer::found(venv, Some(took)))
    }

    /// The environment for test `test`, or `None` (with a warning) when
    /// the skip variable is `1`.
    ///
    /// # Panics
    /// When the environment cannot be had and the variable is not set.
    pub fn require(&self, test: &str) -> Option<PythonEnv> {
        if std::env::var(self.skip_env).is_ok_and(|v| v == "1") {
            eprintln!("warning: {test}: skipped, {}=1", self.skip_env);
            return None;
        }
        match self.ensure() {
            Ok(env) => Some(env),
            Err(e) => panic!(
                "{test}: needs {} in a Python virtual environment, which cannot be had:\n{e}\n\n\
                 The test installs them by itself from PyPI into {}. Connect to PyPI, or set \
                 {}=1 to skip (with a warning).",
                self.pins.join(" "),
                self.venv_dir().display(),
                self.skip_env
            ),
        }
    }
}
