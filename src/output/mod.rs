//! Output: VTK XML frames (.vtu), the ParaView time collection (.pvd) and probe CSV files.
//! Every whole-file writer goes through [`write_atomic`], so a crash never leaves a torn file.

pub mod atomic;
pub mod csv;
pub mod pvd;
pub mod step_log;
pub mod vtu;
pub mod vtu_read;

pub use atomic::write_atomic;
pub use csv::{CsvWriter, write_table};
pub use pvd::{PvdWriter, read_pvd};
pub use vtu::{Field, FieldData, encode_vtu, write_particles, write_vtu};
