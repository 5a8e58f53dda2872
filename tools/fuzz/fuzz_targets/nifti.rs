//! NIfTI-1 parser (src/volume/io.rs `decode_nifti`: gzip or plain): any bytes give a volume
//! or one error, never a panic, a hang or an allocation beyond the volume size limit.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(v) = voltex::volume::io::decode_nifti(std::path::Path::new("f.nii"), data) {
        // A parsed volume is self-consistent.
        assert_eq!(v.voxels.len(), v.dims.iter().product::<usize>());
    }
});
