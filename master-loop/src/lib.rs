//! The communication steps of `dlpm_cosim.master.run` (python/dlpm_cosim/master.py) in compiled
//! code: the same FMI 2.0 calls on the same two instances, with the same value references and
//! buffers, in the same order (Jacobi: both FMUs' outputs at t_k straight into row k of the
//! result table, the controller's `sel` into a fixed buffer, the three sets from that row, the
//! two doSteps), so a run gives the Python loop's table bit for bit (a test compares them). What
//! it saves is the interpreter and ctypes between the calls: ≈ 1 µs per call, 9 calls per step.
//!
//! The function pointers are those fmpy's ctypes library already holds (the master passes
//! their addresses), so nothing is loaded twice. Nothing here panics or allocates: only the
//! calls and the pointer arithmetic over the buffers the caller sized.

use std::ffi::c_void;

type GetReal = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut f64) -> i32;
type GetInteger = unsafe extern "C" fn(*mut c_void, *const u32, usize, *mut i32) -> i32;
type SetReal = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64) -> i32;
type SetInteger = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const i32) -> i32;
type DoStep = unsafe extern "C" fn(*mut c_void, f64, f64, i32) -> i32;

/// The loop's calls, instances, value references and buffers (python/dlpm_cosim/master.py,
/// `_CompiledLoop`, fills it; the field order is the C layout both sides use).
#[repr(C)]
pub struct Loop {
    pub plant: *mut c_void,
    pub ctrl: *mut c_void,
    pub get_p: Option<GetReal>,
    pub get_c: Option<GetReal>,
    pub geti_c: Option<GetInteger>,
    pub setr_c: Option<SetReal>,
    pub setr_p: Option<SetReal>,
    pub seti_p: Option<SetInteger>,
    pub step_c: Option<DoStep>,
    pub step_p: Option<DoStep>,
    /// The plant's and the controller's recorded reals (one get each per step), in table order.
    pub vr_p: *const u32,
    pub n_p: usize,
    pub vr_c: *const u32,
    pub n_c: usize,
    /// The exchanges: controller y (9), plant i (40), controller sel (40), plant sel (40), and
    /// the controller's offset_meas (6; `n_off` 0: not connected).
    pub vr_cy: *const u32,
    pub vr_pi: *const u32,
    pub vr_csel: *const u32,
    pub vr_psel: *const u32,
    pub vr_coff: *const u32,
    pub n_off: usize,
    /// Row 0 of the table, its row length in values, and the columns of the plant's block (y
    /// first), the controller's block, i and offset_meas.
    pub table: *mut f64,
    pub row: usize,
    pub col_c: usize,
    pub col_i: usize,
    pub col_off: usize,
    /// The 40 quadrants between the controller's get and the plant's set.
    pub sel: *mut i32,
    /// The communication step, s.
    pub h: f64,
}

/// Where the loop stopped on a status of Error or Fatal: the step, the group of calls (1 the
/// two gets, 2 the exchange, 3 the two doSteps) and their statuses in the master's order.
#[repr(C)]
pub struct Stop {
    pub k: u64,
    pub group: u32,
    pub status: [i32; 5],
}

const ERROR: i32 = 3;

/// Runs communication points k0 .. k1 (exclusive) of a run of `n_steps` steps: at each, the
/// outputs at t_k into row k, then (unless k = n_steps) the exchange and both steps over
/// [t_k, t_k + h] with t_k = k·h. Returns the rows done (k + 1 after row k was read). A status
/// of Error or Fatal stops the loop after its group of calls and fills `stop` (its group is 0
/// otherwise); Warning and Discard go on, as in the master.
///
/// # Safety
/// `l` and `stop` valid; every pointer in `l` valid for the lengths it gives and the table for
/// rows up to n_steps; the function pointers those of the two instances' libraries.
#[no_mangle]
pub unsafe extern "C" fn dlpm_master_steps(
    l: *const Loop,
    k0: u64,
    k1: u64,
    n_steps: u64,
    stop: *mut Stop,
) -> u64 {
    if l.is_null() || stop.is_null() {
        return k0;
    }
    let l = &*l;
    let stop = &mut *stop;
    stop.group = 0;
    let (
        Some(get_p),
        Some(get_c),
        Some(geti_c),
        Some(setr_c),
        Some(setr_p),
        Some(seti_p),
        Some(step_c),
        Some(step_p),
    ) = (
        l.get_p, l.get_c, l.geti_c, l.setr_c, l.setr_p, l.seti_p, l.step_c, l.step_p,
    )
    else {
        return k0;
    };
    let mut fail = |k: u64, group: u32, s: [i32; 5]| {
        stop.k = k;
        stop.group = group;
        stop.status = s;
    };
    let mut k = k0;
    while k < k1 && k <= n_steps {
        // the same t as the master's `k * h` (Python floats are f64)
        let t = k as f64 * l.h;
        let row = l.table.add((k as usize).wrapping_mul(l.row));
        let s1 = get_p(l.plant, l.vr_p, l.n_p, row);
        let s2 = get_c(l.ctrl, l.vr_c, l.n_c, row.add(l.col_c));
        if s1 >= ERROR || s2 >= ERROR {
            fail(k, 1, [s1, s2, 0, 0, 0]);
            return k;
        }
        if k == n_steps {
            return k + 1;
        }
        let s1 = geti_c(l.ctrl, l.vr_csel, 40, l.sel);
        let s2 = setr_c(l.ctrl, l.vr_cy, 9, row);
        let s3 = setr_p(l.plant, l.vr_pi, 40, row.add(l.col_i));
        let s4 = seti_p(l.plant, l.vr_psel, 40, l.sel);
        let s5 = if l.n_off > 0 {
            setr_c(l.ctrl, l.vr_coff, l.n_off, row.add(l.col_off))
        } else {
            0
        };
        if s1.max(s2).max(s3).max(s4).max(s5) >= ERROR {
            fail(k, 2, [s1, s2, s3, s4, s5]);
            return k + 1;
        }
        let s1 = step_c(l.ctrl, t, l.h, 1);
        let s2 = step_p(l.plant, t, l.h, 1);
        if s1 >= ERROR || s2 >= ERROR {
            fail(k, 3, [s1, s2, 0, 0, 0]);
            return k + 1;
        }
        k += 1;
    }
    k
}
