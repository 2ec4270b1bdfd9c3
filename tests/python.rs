//! The Python package (`python/`) built and tested as a user gets it:
//! `pip install ./python` into a virtual environment of pinned test tools
//! under the target directory (made on first use, reused after), then its
//! pytest suite (which compares runs with this binary's CSV and JSON and
//! checks the type stubs with mypy's stubtest). `cargo test --workspace`
//! runs it, so the README's test command covers Python too.
//! `BONDCELL_SKIP_PYTHON=1` skips it with a warning; `BONDCELL_HEAVY=1`
//! adds the benchmarks (`python/tests/test_bench.py`: the Python
//! overhead, `run_many` against a loop, the 1,000-run cell sweep on Dask
//! with a killed worker) and prints their figures.

use std::path::Path;
use std::process::Command;

use bondcell_pyenv::{target_dir, Toolset};

/// The test tools, pinned.
const TOOLS: Toolset = Toolset {
    name: "python-package-venv",
    pins: &[
        "maturin==1.16.0",
        "pytest==9.2.0",
        "numpy==2.4.6",
        "pandas==3.1.2",
        "pandas-stubs==3.1.2.261202",
        "polars==2.2.0",
        "mypy==2.5.0",
        "dask==2026.11.0",
        "distributed==2026.11.0",
    ],
    skip_env: "BONDCELL_SKIP_PYTHON",
};

/// A command without the variables cargo sets for a test binary (a
/// nested cargo must not take them for its own), `PATH` led by the venv.
fn clean<'a>(cmd: &'a mut Command, venv: &Path) -> &'a mut Command {
    for (k, _) in std::env::vars_os() {
        let k = k.to_string_lossy().into_owned();
        if k.starts_with("CARGO_") && k != "CARGO_HOME" || k == "RUSTFLAGS" {
            cmd.env_remove(&k);
        }
    }
    let path = std::env::var_os("PATH").unwrap_or_default();
    let mut paths = vec![venv.join("bin")];
    paths.extend(std::env::split_paths(&path));
    cmd.env("PATH", std::env::join_paths(paths).unwrap_or(path))
}

fn run(cmd: &mut Command, what: &str) {
    let out = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e}"));
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    print!("{stdout}");
    eprint!("{stderr}");
    assert!(out.status.success(), "{what} failed ({})", out.status);
}

#[test]
fn python_package_installs_and_passes_its_tests() {
    let Some(env) = TOOLS.require("python_package_installs_and_passes_its_tests") else {
        return;
    };
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    // The extension's release build is cached here (the first one takes
    // minutes; later ones relink what changed).
    let build_dir = target_dir().join("python-extension");
    run(
        clean(&mut Command::new(&env.python), &env.venv)
            .args([
                "-m",
                "pip",
                "install",
                "--disable-pip-version-check",
                "--no-input",
                "--no-build-isolation",
                "--no-deps",
                "--force-reinstall",
                "./python",
            ])
            .env("CARGO_TARGET_DIR", &build_dir)
            .current_dir(root),
        "pip install ./python",
    );
    let mut pytest = vec!["-m", "pytest", "-q", "-p", "no:cacheprovider"];
    if std::env::var_os("BONDCELL_HEAVY").is_some_and(|v| v == "1") {
        // Everything, the benchmarks included, their figures printed.
        pytest.extend(["-m", "heavy or not heavy", "-s"]);
    }
    pytest.push("python/tests");
    run(
        clean(&mut Command::new(&env.python), &env.venv)
            .args(&pytest)
            .env("BONDCELL_BIN", env!("CARGO_BIN_EXE_bondcell"))
            .current_dir(root),
        "pytest python/tests",
    );
}
