pub use digilap_ffi::*;
