//! The drive cycle of a job: a standard cycle by name or a CSV file.

use std::path::Path;

use bondcell_cycles::{CycleImport, DriveCycle, SpeedUnit, StandardCycle};

use crate::error::JobError;

/// A standard cycle (`udds`, see `bondcell cycle list`) or a CSV file,
/// with the speed unit of a file whose header does not name one.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct CycleRef {
    /// The standard cycle's id or the file's path.
    pub name: String,
    /// The speed unit of a CSV file (km/h when neither this nor the
    /// header says); refused for a standard cycle, which has its own.
    pub unit: Option<SpeedUnit>,
}

impl CycleRef {
    /// A standard cycle or a file, its unit from its header (else km/h).
    pub fn named(name: impl Into<String>) -> CycleRef {
        CycleRef {
            name: name.into(),
            unit: None,
        }
    }

    /// Read the cycle. `--unit` with a standard cycle, whose speeds carry
    /// their unit, is refused; a file that cannot be read as a cycle, or a
    /// name that is neither, is refused with the reason.
    pub fn load(&self) -> Result<DriveCycle, JobError> {
        let name = self.name.as_str();
        if let Ok(c) = name.parse::<StandardCycle>() {
            if self.unit.is_some() {
                return Err(JobError::setting(format!(
                    "--unit does not apply to `{name}`: a standard cycle has its own unit; --unit is for CSV files"
                )));
            }
            return Ok(c.load());
        }
        let path = Path::new(name);
        if path.exists() {
            let import = match self.unit {
                Some(u) => CycleImport::new().speed_unit(u),
                None => CycleImport::new().default_speed_unit(SpeedUnit::Kmh),
            };
            return import
                .read_path(path)
                .map_err(|e| JobError::setting(format!("{}: {e}", path.display())));
        }
        let known: Vec<&str> = StandardCycle::all().iter().map(|c| c.id()).collect();
        Err(JobError::setting(format!(
            "`{name}` is neither a standard cycle ({}) nor a file",
            known.join(", ")
        )))
    }
}
