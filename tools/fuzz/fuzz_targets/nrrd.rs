//! NRRD parser (src/volume/io.rs `parse_nrrd`): any bytes give a volume or one error, never
//! a panic or a hang (a detached `data file` is read only if it is a regular file of
//! bounded size).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(v) = voltex::volume::io::parse_nrrd(std::path::Path::new("fuzz-input/f.nrrd"), data) {
        assert_eq!(v.voxels.len(), v.dims.iter().product::<usize>());
    }
});
