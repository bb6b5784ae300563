//! The C interface of IPOPT (`IpStdCInterface.h`, `IpReturnCodes_inc.h`):
//! declarations only, used by the parent module.

use std::ffi::{c_char, c_int, c_void};

pub type Index = c_int;
pub type Number = f64;
pub type Bool = c_int;
pub type UserDataPtr = *mut c_void;

#[repr(C)]
pub struct IpoptProblemInfo {
    _private: [u8; 0],
}
pub type IpoptProblem = *mut IpoptProblemInfo;

pub type Eval_F_CB = extern "C" fn(Index, *mut Number, Bool, *mut Number, UserDataPtr) -> Bool;
pub type Eval_Grad_F_CB = extern "C" fn(Index, *mut Number, Bool, *mut Number, UserDataPtr) -> Bool;
pub type Eval_G_CB =
    extern "C" fn(Index, *mut Number, Bool, Index, *mut Number, UserDataPtr) -> Bool;
pub type Eval_Jac_G_CB = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Index,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    UserDataPtr,
) -> Bool;
pub type Eval_H_CB = extern "C" fn(
    Index,
    *mut Number,
    Bool,
    Number,
    Index,
    *mut Number,
    Bool,
    Index,
    *mut Index,
    *mut Index,
    *mut Number,
    UserDataPtr,
) -> Bool;
pub type Intermediate_CB = extern "C" fn(
    Index,
    Index,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Number,
    Index,
    UserDataPtr,
) -> Bool;

// ApplicationReturnStatus.
pub const SOLVE_SUCCEEDED: c_int = 0;
pub const SOLVED_TO_ACCEPTABLE_LEVEL: c_int = 1;
pub const INFEASIBLE_PROBLEM_DETECTED: c_int = 2;
pub const SEARCH_DIRECTION_BECOMES_TOO_SMALL: c_int = 3;
pub const DIVERGING_ITERATES: c_int = 4;
pub const USER_REQUESTED_STOP: c_int = 5;
pub const FEASIBLE_POINT_FOUND: c_int = 6;
pub const MAXIMUM_ITERATIONS_EXCEEDED: c_int = -1;
pub const RESTORATION_FAILED: c_int = -2;
pub const ERROR_IN_STEP_COMPUTATION: c_int = -3;
pub const MAXIMUM_CPUTIME_EXCEEDED: c_int = -4;
pub const NOT_ENOUGH_DEGREES_OF_FREEDOM: c_int = -10;
pub const INVALID_PROBLEM_DEFINITION: c_int = -11;
pub const INVALID_OPTION: c_int = -12;
pub const INVALID_NUMBER_DETECTED: c_int = -13;

#[link(name = "ipopt")]
extern "C" {
    pub fn CreateIpoptProblem(
        n: Index,
        x_L: *mut Number,
        x_U: *mut Number,
        m: Index,
        g_L: *mut Number,
        g_U: *mut Number,
        nele_jac: Index,
        nele_hess: Index,
        index_style: Index,
        eval_f: Eval_F_CB,
        eval_g: Eval_G_CB,
        eval_grad_f: Eval_Grad_F_CB,
        eval_jac_g: Eval_Jac_G_CB,
        eval_h: Eval_H_CB,
    ) -> IpoptProblem;
    pub fn FreeIpoptProblem(p: IpoptProblem);
    pub fn AddIpoptStrOption(p: IpoptProblem, keyword: *mut c_char, val: *mut c_char) -> Bool;
    pub fn AddIpoptNumOption(p: IpoptProblem, keyword: *mut c_char, val: Number) -> Bool;
    pub fn AddIpoptIntOption(p: IpoptProblem, keyword: *mut c_char, val: c_int) -> Bool;
    pub fn SetIpoptProblemScaling(
        p: IpoptProblem,
        obj_scaling: Number,
        x_scaling: *mut Number,
        g_scaling: *mut Number,
    ) -> Bool;
    pub fn SetIntermediateCallback(p: IpoptProblem, cb: Intermediate_CB) -> Bool;
    pub fn IpoptSolve(
        p: IpoptProblem,
        x: *mut Number,
        g: *mut Number,
        obj_val: *mut Number,
        mult_g: *mut Number,
        mult_x_L: *mut Number,
        mult_x_U: *mut Number,
        user_data: UserDataPtr,
    ) -> c_int;
}
