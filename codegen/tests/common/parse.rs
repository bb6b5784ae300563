//! A tiny infix parser building DAG expressions, so tests read like maths:
//! `sin(x^2) * k`. Variables are looked up in `vars` (they become `Var(i)`),
//! other names in `params` (`Param(i)`). Functions: the built-ins of the DAG,
//! `if(c, a, b)`, `not(c)`, and comparisons `< <= > >= == !=`.

use vdm_codegen::dag::{Dag, ExprId, Node};
use vdm_codegen::ops::{BinaryOp, TernaryOp, UnaryOp};

/// Parses `src` into `dag` with the simplifying constructors. Panics on a syntax error (test input is fixed).
pub fn expr(dag: &mut Dag, src: &str, vars: &[&str], params: &[&str]) -> ExprId {
    parse(dag, src, vars, params, false)
}

/// Parses `src` into `dag` storing every node as written (no simplification).
pub fn raw_expr(dag: &mut Dag, src: &str, vars: &[&str], params: &[&str]) -> ExprId {
    parse(dag, src, vars, params, true)
}

fn parse(dag: &mut Dag, src: &str, vars: &[&str], params: &[&str], raw: bool) -> ExprId {
    let tokens = lex(src);
    let mut p = Parser {
        dag,
        tokens,
        pos: 0,
        vars,
        params,
        raw,
    };
    let e = p.cmp();
    assert!(
        p.pos == p.tokens.len(),
        "trailing input in {src:?} at token {}",
        p.pos
    );
    e
}

#[derive(Clone, Debug, PartialEq)]
enum Tok {
    Num(f64),
    Name(String),
    Sym(String),
}

fn lex(src: &str) -> Vec<Tok> {
    let chars: Vec<char> = src.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        if c.is_whitespace() {
            i += 1;
        } else if c.is_ascii_digit() || c == '.' {
            let start = i;
            while i < chars.len()
                && (chars[i].is_ascii_digit()
                    || chars[i] == '.'
                    || chars[i] == 'e'
                    || ((chars[i] == '-' || chars[i] == '+') && chars[i - 1] == 'e'))
            {
                i += 1;
            }
            let s: String = chars[start..i].iter().collect();
            out.push(Tok::Num(s.parse().expect("number")));
        } else if c.is_alphabetic() || c == '_' {
            let start = i;
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            out.push(Tok::Name(chars[start..i].iter().collect()));
        } else {
            let two: String = chars[i..(i + 2).min(chars.len())].iter().collect();
            if ["<=", ">=", "==", "!="].contains(&two.as_str()) {
                out.push(Tok::Sym(two));
                i += 2;
            } else {
                out.push(Tok::Sym(c.to_string()));
                i += 1;
            }
        }
    }
    out
}

struct Parser<'a> {
    dag: &'a mut Dag,
    tokens: Vec<Tok>,
    pos: usize,
    vars: &'a [&'a str],
    params: &'a [&'a str],
    raw: bool,
}

impl Parser<'_> {
    fn un(&mut self, op: UnaryOp, a: ExprId) -> ExprId {
        if self.raw {
            self.dag.intern(Node::Unary(op, a))
        } else {
            self.dag.unary(op, a)
        }
    }

    fn bin(&mut self, op: BinaryOp, a: ExprId, b: ExprId) -> ExprId {
        if self.raw {
            self.dag.intern(Node::Binary(op, a, b))
        } else {
            self.dag.binary(op, a, b)
        }
    }

    fn ter(&mut self, op: TernaryOp, a: ExprId, b: ExprId, c: ExprId) -> ExprId {
        if self.raw {
            self.dag.intern(Node::Ternary(op, a, b, c))
        } else {
            self.dag.ternary(op, a, b, c)
        }
    }

    fn peek_sym(&self) -> Option<&str> {
        match self.tokens.get(self.pos) {
            Some(Tok::Sym(s)) => Some(s.as_str()),
            _ => None,
        }
    }

    fn expect(&mut self, s: &str) {
        assert_eq!(
            self.peek_sym(),
            Some(s),
            "expected {s} at token {}",
            self.pos
        );
        self.pos += 1;
    }

    fn cmp(&mut self) -> ExprId {
        let a = self.add();
        let op = self.peek_sym().map(str::to_string);
        let Some(op) = op.filter(|o| ["<", "<=", ">", ">=", "==", "!="].contains(&o.as_str()))
        else {
            return a;
        };
        self.pos += 1;
        let b = self.add();
        let op = match op.as_str() {
            "<" => BinaryOp::Lt,
            "<=" => BinaryOp::Le,
            ">" => BinaryOp::Gt,
            ">=" => BinaryOp::Ge,
            "==" => BinaryOp::Eq,
            _ => BinaryOp::Ne,
        };
        self.bin(op, a, b)
    }

    fn add(&mut self) -> ExprId {
        let mut a = self.mul();
        loop {
            match self.peek_sym() {
                Some("+") => {
                    self.pos += 1;
                    let b = self.mul();
                    a = self.bin(BinaryOp::Add, a, b);
                }
                Some("-") => {
                    self.pos += 1;
                    let b = self.mul();
                    a = self.bin(BinaryOp::Sub, a, b);
                }
                _ => return a,
            }
        }
    }

    fn mul(&mut self) -> ExprId {
        let mut a = self.unary();
        loop {
            match self.peek_sym() {
                Some("*") => {
                    self.pos += 1;
                    let b = self.unary();
                    a = self.bin(BinaryOp::Mul, a, b);
                }
                Some("/") => {
                    self.pos += 1;
                    let b = self.unary();
                    a = self.bin(BinaryOp::Div, a, b);
                }
                _ => return a,
            }
        }
    }

    fn unary(&mut self) -> ExprId {
        if self.peek_sym() == Some("-") {
            self.pos += 1;
            let a = self.unary();
            return self.un(UnaryOp::Neg, a);
        }
        let base = self.atom();
        if self.peek_sym() == Some("^") {
            self.pos += 1;
            let e = self.unary();
            return self.bin(BinaryOp::Pow, base, e);
        }
        base
    }

    fn args(&mut self) -> Vec<ExprId> {
        self.expect("(");
        let mut args = vec![self.cmp()];
        while self.peek_sym() == Some(",") {
            self.pos += 1;
            args.push(self.cmp());
        }
        self.expect(")");
        args
    }

    fn atom(&mut self) -> ExprId {
        let tok = self.tokens.get(self.pos).cloned();
        self.pos += 1;
        match tok {
            Some(Tok::Num(x)) => self.dag.intern(Node::constant(x)),
            Some(Tok::Sym(s)) if s == "(" => {
                let e = self.cmp();
                self.expect(")");
                e
            }
            Some(Tok::Name(n)) if self.peek_sym() == Some("(") => {
                let a = self.args();
                use BinaryOp as B;
                use TernaryOp as T;
                use UnaryOp as U;
                let unary = [
                    ("sin", U::Sin),
                    ("cos", U::Cos),
                    ("tan", U::Tan),
                    ("atan", U::Atan),
                    ("exp", U::Exp),
                    ("log", U::Log),
                    ("sqrt", U::Sqrt),
                    ("tanh", U::Tanh),
                    ("abs", U::Abs),
                    ("not", U::Not),
                ];
                let binary = [
                    ("atan2", B::Atan2),
                    ("min", B::Min),
                    ("max", B::Max),
                    ("and", B::And),
                    ("or", B::Or),
                ];
                let ternary = [("smin", T::Smin), ("smax", T::Smax), ("if", T::If)];
                match (
                    a.as_slice(),
                    lookup(&unary, &n),
                    lookup(&binary, &n),
                    lookup(&ternary, &n),
                ) {
                    ([x], Some(op), _, _) => self.un(op, *x),
                    ([x, y], _, Some(op), _) => self.bin(op, *x, *y),
                    ([x, y, z], _, _, Some(op)) => self.ter(op, *x, *y, *z),
                    _ => panic!("unknown function {n}/{}", a.len()),
                }
            }
            Some(Tok::Name(n)) => {
                if let Some(i) = self.vars.iter().position(|v| *v == n) {
                    self.dag.var(i as u32)
                } else if let Some(i) = self.params.iter().position(|v| *v == n) {
                    self.dag.param(i as u32)
                } else {
                    panic!("unknown name {n}")
                }
            }
            other => panic!("unexpected {other:?}"),
        }
    }
}

fn lookup<T: Copy>(list: &[(&str, T)], name: &str) -> Option<T> {
    list.iter().find(|(n, _)| *n == name).map(|(_, op)| *op)
}
