use super::*;
use std::ffi::c_int;

/// The first-release sizes the header states (64-bit platforms) are the ones enforced.
#[test]
#[cfg(target_pointer_width = "64")]
fn first_release_sizes_are_the_documented_numbers() {
    assert_eq!(context::digilap_context_options::FIRST_RELEASE_SIZE, 40);
    assert_eq!(image::digilap_selection::FIRST_RELEASE_SIZE, 56);
    assert_eq!(operator::digilap_operator_params::FIRST_RELEASE_SIZE, 40);
    assert_eq!(std::mem::size_of::<operator::digilap_operator_params>(), 48);
    assert_eq!(shape_dna::digilap_shape_dna_options::FIRST_RELEASE_SIZE, 40);
}

/// A "second release" of an options struct: `b` appended after the first release's `a`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
struct Grown {
    struct_size: usize,
    a: f64,
    b: f64,
}

// SAFETY: repr(C), `struct_size` first, no padding, plain fields.
unsafe impl SizedOptions for Grown {
    const NAME: &'static str = "grown";
    const FIRST_RELEASE_SIZE: usize = 16;
    fn defaults() -> Self {
        Grown {
            struct_size: 24,
            a: 1.0,
            b: 2.0,
        }
    }
}

/// Word `i` of a test buffer, through its raw pointer (the calls under test alias it).
fn word(base: *mut f64, i: usize) -> f64 {
    // SAFETY: tests index within their buffers.
    unsafe { base.add(i).read() }
}

fn set_word(base: *mut f64, i: usize, value: f64) {
    // SAFETY: as above.
    unsafe { base.add(i).write(value) }
}

#[test]
fn an_older_caller_gets_defaults_for_the_fields_it_lacks() {
    // The caller's first-release struct {struct_size, a}, then bytes that are not its own.
    let mut memory = [7.0f64; 4];
    let base = memory.as_mut_ptr();
    write_defaults(base.cast::<Grown>(), 16).unwrap();
    assert_eq!(
        word(base, 0).to_bits(),
        16,
        "struct_size = the caller's sizeof"
    );
    assert_eq!(word(base, 1), 1.0);
    assert_eq!(
        [word(base, 2), word(base, 3)],
        [7.0, 7.0],
        "nothing written past it"
    );
    set_word(base, 1, 5.0);
    let read = read_options(base.cast::<Grown>().cast_const()).unwrap();
    assert_eq!((read.a, read.b), (5.0, 2.0), "b takes its default");
}

#[test]
fn a_newer_caller_is_read_while_its_unknown_fields_are_zero() {
    let mut memory = [7.0f64; 5]; // {struct_size, a, b, c (unknown here)}, one spare
    let base = memory.as_mut_ptr();
    let newer = base.cast::<Grown>();
    write_defaults(newer, 32).unwrap();
    assert_eq!(word(base, 0).to_bits(), 32);
    assert_eq!(
        [1, 2, 3].map(|i| word(base, i)),
        [1.0, 2.0, 0.0],
        "unknown zeroed"
    );
    assert_eq!(word(base, 4), 7.0);
    assert_eq!(read_options(newer.cast_const()).unwrap().b, 2.0);
    set_word(base, 3, 3.0);
    let refused = read_options(newer.cast_const()).unwrap_err();
    assert_eq!(refused.status, digilap_status::DIGILAP_INVALID_ARGUMENT);
    assert!(
        refused.message.contains("past the 24 bytes"),
        "{}",
        refused.message
    );
}

#[test]
fn sizes_no_release_has_are_refused() {
    let mut memory = [0.0f64; 3];
    let base = memory.as_mut_ptr();
    let ptr = base.cast::<Grown>();
    for size in [0, 8, 15, 1 << 20] {
        assert!(write_defaults(ptr, size).is_err(), "{size}");
        set_word(base, 0, f64::from_bits(size as u64));
        assert!(read_options(ptr.cast_const()).is_err(), "{size}");
    }
    assert_eq!(word(base, 1), 0.0, "nothing written on failure");
    let null = write_defaults(std::ptr::null_mut::<Grown>(), 24).unwrap_err();
    assert_eq!(null.status, digilap_status::DIGILAP_NULL_POINTER);
}

#[test]
fn options_structs_have_no_padding() {
    // Every byte belongs to a field, so bytes copied by size are whole fields.
    use std::mem::size_of;
    assert_eq!(
        size_of::<digilap_operator_params>(),
        size_of::<usize>() + 3 * size_of::<f64>() + 4 * size_of::<c_int>()
    );
    assert_eq!(
        size_of::<digilap_selection>(),
        2 * size_of::<usize>()
            + 2 * size_of::<f64>()
            + size_of::<*const i64>()
            + 4 * size_of::<c_int>()
    );
    assert_eq!(
        size_of::<digilap_context_options>(),
        3 * size_of::<usize>() + size_of::<u64>() + size_of::<*mut std::ffi::c_void>()
    );
    assert_eq!(
        digilap_context_options::defaults().struct_size,
        size_of::<digilap_context_options>()
    );
    assert_eq!(
        digilap_operator_params::defaults().struct_size,
        size_of::<digilap_operator_params>()
    );
    assert_eq!(
        digilap_selection::defaults().struct_size,
        size_of::<digilap_selection>()
    );
    assert_eq!(
        size_of::<digilap_shape_dna_options>(),
        2 * size_of::<usize>() + size_of::<f64>() + 4 * size_of::<c_int>()
    );
    assert_eq!(
        digilap_shape_dna_options::defaults().struct_size,
        size_of::<digilap_shape_dna_options>()
    );
}
