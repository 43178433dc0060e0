//! A machine is shared by threads at once, and the last error message is each thread's
//! own: two threads failing differently on one machine each read their own message, while
//! a third computes on it without error.

#![allow(clippy::unwrap_used, clippy::panic, clippy::indexing_slicing)]

use std::ffi::CStr;
use std::ptr;

use hexa_ffi::*;

fn last_message() -> String {
    let mut buf = [0 as core::ffi::c_char; 256];
    // SAFETY: a buffer of 256 bytes.
    unsafe { hexa_last_error_message(buf.as_mut_ptr(), buf.len()) };
    // SAFETY: NUL-terminated by hexa_last_error_message.
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_str()
        .unwrap()
        .to_owned()
}

/// A handle that may cross threads: the C API's contract says a machine may be used by any
/// number of threads at once.
#[derive(Clone, Copy)]
struct Shared(*const HexaMachine);
// SAFETY: HexaMachine is immutable behind its handle (the C API's threading contract).
unsafe impl Send for Shared {}

#[test]
fn messages_are_per_thread_and_a_machine_is_shared() {
    let mut m = ptr::null_mut();
    // SAFETY: NULL joints (the default) and a writable handle.
    let made = unsafe { hexa_machine_ingersoll(ptr::null(), &mut m) };
    assert_eq!(made, HEXA_OK);
    let shared = Shared(m);
    let mut home = [0.0; 6];
    // SAFETY: a live handle and an array of six.
    let got = unsafe { hexa_machine_home(m, home.as_mut_ptr(), 6) };
    assert_eq!(got, HEXA_OK);
    std::thread::scope(|s| {
        let nan = s.spawn(move || {
            let shared = shared;
            let mut out = Vec::new();
            for _ in 0..200 {
                let q = [f64::NAN; 6];
                let mut l = [0.0; 6];
                // SAFETY: a live handle and arrays of six.
                let st = unsafe { hexa_ik(shared.0, q.as_ptr(), 6, l.as_mut_ptr(), 6) };
                out.push((st, last_message()));
            }
            out
        });
        let short = s.spawn(move || {
            let shared = shared;
            let mut out = Vec::new();
            for _ in 0..200 {
                let mut l = [0.0; 6];
                // SAFETY: a live handle; q has 6 elements, 5 are claimed.
                let st = unsafe { hexa_ik(shared.0, home.as_ptr(), 5, l.as_mut_ptr(), 6) };
                out.push((st, last_message()));
            }
            out
        });
        let fine = s.spawn(move || {
            let shared = shared;
            let mut first = None;
            for _ in 0..200 {
                let mut l = [0.0; 6];
                // SAFETY: a live handle and arrays of six.
                let st = unsafe { hexa_ik(shared.0, home.as_ptr(), 6, l.as_mut_ptr(), 6) };
                assert_eq!(st, HEXA_OK);
                assert_eq!(*first.get_or_insert(l), l);
            }
            // SAFETY: a query of the length alone.
            unsafe { hexa_last_error_message(ptr::null_mut(), 0) }
        });
        for (st, msg) in nan.join().unwrap() {
            assert_eq!(st, HEXA_ERR_NON_FINITE);
            assert_eq!(msg, "q[0] is not finite (NaN)");
        }
        for (st, msg) in short.join().unwrap() {
            assert_eq!(st, HEXA_ERR_LENGTH);
            assert_eq!(msg, "q_len: expected 6, got 5");
        }
        assert_eq!(
            fine.join().unwrap(),
            0,
            "a thread without errors has no message"
        );
    });
    // SAFETY: a live handle, freed once.
    unsafe { hexa_machine_free(m) };
}
