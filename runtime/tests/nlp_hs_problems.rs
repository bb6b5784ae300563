//! The Hock-Schittkowski problems of the solver tests (Hock & Schittkowski,
//! "Test Examples for Nonlinear Programming Codes", 1981): published starting
//! points and optimal objective values. Included by `nlp_hs.rs`.
#![allow(dead_code)]

#[path = "nlp_util.rs"]
pub mod nlp_util;

use nlp_util::{Hd, TestProblem, INF};

fn none(_: &[Hd], _: &mut [Hd]) {}

pub fn hs001() -> TestProblem {
    TestProblem {
        name: "HS001",
        x0: vec![-2.0, 1.0],
        xl: vec![-INF, -1.5],
        xu: vec![INF, INF],
        gl: vec![],
        gu: vec![],
        obj: |x| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2),
        con: none,
        f_star: 0.0,
    }
}

pub fn hs006() -> TestProblem {
    TestProblem {
        name: "HS006",
        x0: vec![-1.2, 1.0],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![0.0],
        gu: vec![0.0],
        obj: |x| (1.0 - x[0]).powi(2),
        con: |x, g| g[0] = 10.0 * (x[1] - x[0] * x[0]),
        f_star: 0.0,
    }
}

pub fn hs007() -> TestProblem {
    TestProblem {
        name: "HS007",
        x0: vec![2.0, 2.0],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![0.0],
        gu: vec![0.0],
        obj: |x| (1.0 + x[0] * x[0]).ln() - x[1],
        con: |x, g| g[0] = (1.0 + x[0] * x[0]).powi(2) + x[1] * x[1] - 4.0,
        f_star: -(3.0f64.sqrt()),
    }
}

pub fn hs010() -> TestProblem {
    TestProblem {
        name: "HS010",
        x0: vec![-10.0, 10.0],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![0.0],
        gu: vec![INF],
        obj: |x| x[0] - x[1],
        con: |x, g| g[0] = -3.0 * x[0] * x[0] + 2.0 * x[0] * x[1] - x[1] * x[1] + 1.0,
        f_star: -1.0,
    }
}

pub fn hs011() -> TestProblem {
    TestProblem {
        name: "HS011",
        x0: vec![4.9, 0.1],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![0.0],
        gu: vec![INF],
        obj: |x| (x[0] - 5.0).powi(2) + x[1] * x[1] - 25.0,
        con: |x, g| g[0] = -(x[0] * x[0]) + x[1],
        f_star: -8.498464223,
    }
}

/// Degenerate: the constraint gradients are linearly dependent at the
/// solution (1, 0) (no KKT point with LICQ).
pub fn hs013() -> TestProblem {
    TestProblem {
        name: "HS013",
        x0: vec![-2.0, -2.0],
        xl: vec![0.0, 0.0],
        xu: vec![INF; 2],
        gl: vec![0.0],
        gu: vec![INF],
        obj: |x| (x[0] - 2.0).powi(2) + x[1] * x[1],
        con: |x, g| g[0] = (1.0 - x[0]).powi(3) - x[1],
        f_star: 1.0,
    }
}

pub fn hs014() -> TestProblem {
    TestProblem {
        name: "HS014",
        x0: vec![2.0, 2.0],
        xl: vec![-INF; 2],
        xu: vec![INF; 2],
        gl: vec![0.0, 0.0],
        gu: vec![0.0, INF],
        obj: |x| (x[0] - 2.0).powi(2) + (x[1] - 1.0).powi(2),
        con: |x, g| {
            g[0] = x[0] - 2.0 * x[1] + 1.0;
            g[1] = -(x[0] * x[0]) / 4.0 - x[1] * x[1] + 1.0;
        },
        f_star: 9.0 - 2.875 * 7.0f64.sqrt(),
    }
}

pub fn hs015() -> TestProblem {
    TestProblem {
        name: "HS015",
        x0: vec![-2.0, 1.0],
        xl: vec![-INF; 2],
        xu: vec![0.5, INF],
        gl: vec![0.0, 0.0],
        gu: vec![INF, INF],
        obj: |x| 100.0 * (x[1] - x[0] * x[0]).powi(2) + (1.0 - x[0]).powi(2),
        con: |x, g| {
            g[0] = x[0] * x[1] - 1.0;
            g[1] = x[0] + x[1] * x[1];
        },
        f_star: 306.5,
    }
}

pub fn hs021() -> TestProblem {
    TestProblem {
        name: "HS021",
        x0: vec![-1.0, -1.0],
        xl: vec![2.0, -50.0],
        xu: vec![50.0, 50.0],
        gl: vec![0.0],
        gu: vec![INF],
        obj: |x| 0.01 * x[0] * x[0] + x[1] * x[1] - 100.0,
        con: |x, g| g[0] = 10.0 * x[0] - x[1] - 10.0,
        f_star: -99.96,
    }
}

pub fn hs028() -> TestProblem {
    TestProblem {
        name: "HS028",
        x0: vec![-4.0, 1.0, 1.0],
        xl: vec![-INF; 3],
        xu: vec![INF; 3],
        gl: vec![0.0],
        gu: vec![0.0],
        obj: |x| (x[0] + x[1]).powi(2) + (x[1] + x[2]).powi(2),
        con: |x, g| g[0] = x[0] + 2.0 * x[1] + 3.0 * x[2] - 1.0,
        f_star: 0.0,
    }
}

/// HS028 with its constraint stated twice (2x the row): a rank-deficient
/// Jacobian with the same solution.
pub fn hs028_dup() -> TestProblem {
    TestProblem {
        name: "HS028 (duplicated constraint)",
        gl: vec![0.0, 0.0],
        gu: vec![0.0, 0.0],
        con: |x, g| {
            g[0] = x[0] + 2.0 * x[1] + 3.0 * x[2] - 1.0;
            g[1] = 2.0 * x[0] + 4.0 * x[1] + 6.0 * x[2] - 2.0;
        },
        ..hs028()
    }
}

pub fn hs032() -> TestProblem {
    TestProblem {
        name: "HS032",
        x0: vec![0.1, 0.7, 0.2],
        xl: vec![0.0; 3],
        xu: vec![INF; 3],
        gl: vec![0.0, 0.0],
        gu: vec![INF, 0.0],
        obj: |x| (x[0] + 3.0 * x[1] + x[2]).powi(2) + 4.0 * (x[0] - x[1]).powi(2),
        con: |x, g| {
            g[0] = 6.0 * x[1] + 4.0 * x[2] - x[0].powi(3) - 3.0;
            g[1] = 1.0 - x[0] - x[1] - x[2];
        },
        f_star: 1.0,
    }
}

pub fn hs035() -> TestProblem {
    TestProblem {
        name: "HS035",
        x0: vec![0.5; 3],
        xl: vec![0.0; 3],
        xu: vec![INF; 3],
        gl: vec![0.0],
        gu: vec![INF],
        obj: |x| {
            9.0 - 8.0 * x[0] - 6.0 * x[1] - 4.0 * x[2]
                + 2.0 * x[0] * x[0]
                + 2.0 * x[1] * x[1]
                + x[2] * x[2]
                + 2.0 * x[0] * x[1]
                + 2.0 * x[0] * x[2]
        },
        con: |x, g| g[0] = 3.0 - x[0] - x[1] - 2.0 * x[2],
        f_star: 1.0 / 9.0,
    }
}

pub fn hs038() -> TestProblem {
    TestProblem {
        name: "HS038",
        x0: vec![-3.0, -1.0, -3.0, -1.0],
        xl: vec![-10.0; 4],
        xu: vec![10.0; 4],
        gl: vec![],
        gu: vec![],
        obj: |x| {
            100.0 * (x[1] - x[0] * x[0]).powi(2)
                + (1.0 - x[0]).powi(2)
                + 90.0 * (x[3] - x[2] * x[2]).powi(2)
                + (1.0 - x[2]).powi(2)
                + 10.1 * ((x[1] - 1.0).powi(2) + (x[3] - 1.0).powi(2))
                + 19.8 * (x[1] - 1.0) * (x[3] - 1.0)
        },
        con: none,
        f_star: 0.0,
    }
}

pub fn hs039() -> TestProblem {
    TestProblem {
        name: "HS039",
        x0: vec![2.0; 4],
        xl: vec![-INF; 4],
        xu: vec![INF; 4],
        gl: vec![0.0, 0.0],
        gu: vec![0.0, 0.0],
        obj: |x| -x[0],
        con: |x, g| {
            g[0] = x[1] - x[0].powi(3) - x[2] * x[2];
            g[1] = x[0] * x[0] - x[1] - x[3] * x[3];
        },
        f_star: -1.0,
    }
}

pub fn hs040() -> TestProblem {
    TestProblem {
        name: "HS040",
        x0: vec![0.8; 4],
        xl: vec![-INF; 4],
        xu: vec![INF; 4],
        gl: vec![0.0; 3],
        gu: vec![0.0; 3],
        obj: |x| -(x[0] * x[1] * x[2] * x[3]),
        con: |x, g| {
            g[0] = x[0].powi(3) + x[1] * x[1] - 1.0;
            g[1] = x[0] * x[0] * x[3] - x[2];
            g[2] = x[3] * x[3] - x[1];
        },
        f_star: -0.25,
    }
}

pub fn hs043() -> TestProblem {
    TestProblem {
        name: "HS043",
        x0: vec![0.0; 4],
        xl: vec![-INF; 4],
        xu: vec![INF; 4],
        gl: vec![0.0; 3],
        gu: vec![INF; 3],
        obj: |x| {
            x[0] * x[0] + x[1] * x[1] + 2.0 * x[2] * x[2] + x[3] * x[3]
                - 5.0 * x[0]
                - 5.0 * x[1]
                - 21.0 * x[2]
                + 7.0 * x[3]
        },
        con: |x, g| {
            g[0] = 8.0 - x[0] * x[0] - x[1] * x[1] - x[2] * x[2] - x[3] * x[3] - x[0] + x[1] - x[2]
                + x[3];
            g[1] = 10.0 - x[0] * x[0] - 2.0 * x[1] * x[1] - x[2] * x[2] - 2.0 * x[3] * x[3]
                + x[0]
                + x[3];
            g[2] = 5.0 - 2.0 * x[0] * x[0] - x[1] * x[1] - x[2] * x[2] - 2.0 * x[0] + x[1] + x[3];
        },
        f_star: -44.0,
    }
}

pub fn hs046() -> TestProblem {
    TestProblem {
        name: "HS046",
        x0: vec![0.5 * 2.0f64.sqrt(), 1.75, 0.5, 2.0, 2.0],
        xl: vec![-INF; 5],
        xu: vec![INF; 5],
        gl: vec![0.0; 2],
        gu: vec![0.0; 2],
        obj: |x| {
            (x[0] - x[1]).powi(2)
                + (x[2] - 1.0).powi(2)
                + (x[3] - 1.0).powi(4)
                + (x[4] - 1.0).powi(6)
        },
        con: |x, g| {
            g[0] = x[0] * x[0] * x[3] + (x[3] - x[4]).sin() - 1.0;
            g[1] = x[1] + x[2].powi(4) * x[3] * x[3] - 2.0;
        },
        f_star: 0.0,
    }
}

pub fn hs048() -> TestProblem {
    TestProblem {
        name: "HS048",
        x0: vec![3.0, 5.0, -3.0, 2.0, -2.0],
        xl: vec![-INF; 5],
        xu: vec![INF; 5],
        gl: vec![0.0; 2],
        gu: vec![0.0; 2],
        obj: |x| (x[0] - 1.0).powi(2) + (x[1] - x[2]).powi(2) + (x[3] - x[4]).powi(2),
        con: |x, g| {
            g[0] = x[0] + x[1] + x[2] + x[3] + x[4] - 5.0;
            g[1] = x[2] - 2.0 * (x[3] + x[4]) + 3.0;
        },
        f_star: 0.0,
    }
}

/// HS048 plus the sum of its two constraints as a third, dependent row.
pub fn hs048_dep() -> TestProblem {
    TestProblem {
        name: "HS048 (dependent third row)",
        gl: vec![0.0; 3],
        gu: vec![0.0; 3],
        con: |x, g| {
            g[0] = x[0] + x[1] + x[2] + x[3] + x[4] - 5.0;
            g[1] = x[2] - 2.0 * (x[3] + x[4]) + 3.0;
            g[2] = g[0] + g[1];
        },
        ..hs048()
    }
}

pub fn hs065() -> TestProblem {
    TestProblem {
        name: "HS065",
        x0: vec![-5.0, 5.0, 0.0],
        xl: vec![-4.5, -4.5, -5.0],
        xu: vec![4.5, 4.5, 5.0],
        gl: vec![0.0],
        gu: vec![INF],
        obj: |x| (x[0] - x[1]).powi(2) + (x[0] + x[1] - 10.0).powi(2) / 9.0 + (x[2] - 5.0).powi(2),
        con: |x, g| g[0] = 48.0 - x[0] * x[0] - x[1] * x[1] - x[2] * x[2],
        f_star: 0.9535288567,
    }
}

pub fn hs071() -> TestProblem {
    TestProblem {
        name: "HS071",
        x0: vec![1.0, 5.0, 5.0, 1.0],
        xl: vec![1.0; 4],
        xu: vec![5.0; 4],
        gl: vec![25.0, 40.0],
        gu: vec![INF, 40.0],
        obj: |x| x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2],
        con: |x, g| {
            g[0] = x[0] * x[1] * x[2] * x[3];
            g[1] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3];
        },
        f_star: 17.0140173,
    }
}

pub fn hs076() -> TestProblem {
    TestProblem {
        name: "HS076",
        x0: vec![0.5; 4],
        xl: vec![0.0; 4],
        xu: vec![INF; 4],
        gl: vec![0.0; 3],
        gu: vec![INF; 3],
        obj: |x| {
            x[0] * x[0] + 0.5 * x[1] * x[1] + x[2] * x[2] + 0.5 * x[3] * x[3] - x[0] * x[2]
                + x[2] * x[3]
                - x[0]
                - 3.0 * x[1]
                + x[2]
                - x[3]
        },
        con: |x, g| {
            g[0] = 5.0 - x[0] - 2.0 * x[1] - x[2] - x[3];
            g[1] = 4.0 - 3.0 * x[0] - x[1] - 2.0 * x[2] + x[3];
            g[2] = x[1] + 4.0 * x[2] - 1.5;
        },
        f_star: -4.681818181,
    }
}

pub fn hs078() -> TestProblem {
    TestProblem {
        name: "HS078",
        x0: vec![-2.0, 1.5, 2.0, -1.0, -1.0],
        xl: vec![-INF; 5],
        xu: vec![INF; 5],
        gl: vec![0.0; 3],
        gu: vec![0.0; 3],
        obj: |x| x[0] * x[1] * x[2] * x[3] * x[4],
        con: |x, g| {
            g[0] = x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] + x[4] * x[4] - 10.0;
            g[1] = x[1] * x[2] - 5.0 * x[3] * x[4];
            g[2] = x[0].powi(3) + x[1].powi(3) + 1.0;
        },
        f_star: -2.91970041,
    }
}

pub fn hs079() -> TestProblem {
    TestProblem {
        name: "HS079",
        x0: vec![2.0; 5],
        xl: vec![-INF; 5],
        xu: vec![INF; 5],
        gl: vec![0.0; 3],
        gu: vec![0.0; 3],
        obj: |x| {
            (x[0] - 1.0).powi(2)
                + (x[0] - x[1]).powi(2)
                + (x[1] - x[2]).powi(2)
                + (x[2] - x[3]).powi(4)
                + (x[3] - x[4]).powi(4)
        },
        con: |x, g| {
            g[0] = x[0] + x[1] * x[1] + x[2].powi(3) - 2.0 - 3.0 * 2.0f64.sqrt();
            g[1] = x[1] - x[2] * x[2] + x[3] + 2.0 - 2.0 * 2.0f64.sqrt();
            g[2] = x[0] * x[4] - 2.0;
        },
        f_star: 0.0787768209,
    }
}
