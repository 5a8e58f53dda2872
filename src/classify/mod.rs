//! Classification: transfer functions, associated colour, opacity correction
//! (thesis Sect. 2.3 and Eqs 2.17, 2.20). GPU-free.

pub mod iso;
pub mod opacity;
pub mod preint;
pub mod tf;

pub use opacity::correct_opacity;
pub use tf::{associate, TransferFunction};
