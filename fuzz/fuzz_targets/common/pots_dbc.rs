//! The small DBC the whole-file fuzz targets decode with: two pots in ID 0x100.

use shocklog_ingest::dbc::Dbc;
use std::sync::OnceLock;

const DBC: &str = "VERSION \"\"\n\nNS_ :\n\nBS_:\n\nBU_: ECU\n\nBO_ 256 POTS: 4 ECU\n SG_ FL : 0|16@1+ (0.01,0) [0|0] \"mm\" ECU\n SG_ FR : 16|16@1- (0.01,0) [0|0] \"mm\" ECU\n";

/// The DBC, compiled once.
pub fn dbc() -> &'static Dbc {
    static DBC_CELL: OnceLock<Dbc> = OnceLock::new();
    DBC_CELL.get_or_init(|| Dbc::from_bytes(DBC.as_bytes(), "fuzz.dbc").expect("fixed DBC"))
}
