//! A proof that a kernel needs none of naga's run-time checks, so that it can be built without
//! them (issue 12, seconds to the first result: on lavapipe the checks cost about half of the
//! kernel build, README "Kernel build").
//!
//! naga guards, by default, (1) every dynamic index into a private, function or workgroup array,
//! vector or matrix with a clamp (`Restrict`), (2) every integer division and remainder against
//! a zero divisor and `i32::MIN / -1`, and (3) every loop with a counter that ends it after 2⁶⁴
//! iterations. [`prove`] shows, for every entry point of a module, that (1) and (2) cannot
//! happen, and counts the loops that (3) is not needed for:
//!
//! 1. **Indices.** An abstract interpretation of the entry point with integer intervals, every
//!    call analysed with its own arguments (the generated schedule passes body, feather and
//!    coordinate indices as literals, so they are exact), `if` branches refined by their
//!    conditions on local variables and dead branches skipped, loops iterated to a fixpoint
//!    (widened to the type's range, then capped by the loop's guard). Every `Access` whose base
//!    is not in a uniform or storage buffer must have its index interval inside the indexed
//!    type's length. Buffer accesses are left to the driver: Vulkan requires
//!    `robustBufferAccess`, which wgpu enables, so an access out of a binding's range cannot
//!    leave it (wgpu leaves them unchecked already where `robustBufferAccess2` is present).
//! 2. **Divisions.** Every integer divisor's interval excludes 0 (and −1 where the dividend can
//!    be `i32::MIN`).
//! 3. **Loops.** Every loop the analysis reaches is a counted loop (a `for` over a local
//!    counter that only its continuing block changes, by a step the guard's bound leaves room
//!    for: [`counted_loop`]), which ends; [`Proven::unbounded_loops`] counts those that are not,
//!    and a module with one keeps the loop bounding. (The loop bounding once seemed to change
//!    lavapipe's results; the cause was llvmpipe's loop budget, which a dispatch sized for the
//!    bounded kernel's calibration overran: shaders/step.wgsl `loop_budget_spent`.)
//!
//! What cannot be proven is reported ([`Unproven`], with the function and source line) and the
//! kernel is then built with the checks, as before. The proof is conservative: private globals,
//! values read from buffers and struct fields are the whole range of their type.

use std::collections::HashSet;

use naga::valid::{FunctionInfo, ModuleInfo};
use naga::{
    BinaryOperator as Bin, Block, Expression as E, Function, Handle, Literal, MathFunction, Module,
    ScalarKind, Statement as S, TypeInner, UnaryOperator,
};

/// What was proven for a module.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Proven {
    /// Distinct dynamic index expressions into non-buffer arrays, vectors and matrices.
    pub indices: usize,
    /// Distinct integer divisions and remainders.
    pub divisions: usize,
    /// Loops of the module's functions proven to end ([`counted_loop`]).
    pub loops: usize,
    /// Loops not proven to end: where there is one, the module keeps naga's loop bounding.
    pub unbounded_loops: usize,
}

/// Why a module keeps its run-time checks: the first construct the proof could not bound.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Unproven {
    #[error("{at}: index {lo}..={hi} not proven inside 0..{len}")]
    Index {
        at: String,
        lo: i64,
        hi: i64,
        len: u32,
    },
    #[error("{at}: integer divisor {lo}..={hi} may be 0 (or -1 with i32::MIN)")]
    Division { at: String, lo: i64, hi: i64 },
    #[error("{at}: {what} is not supported by the proof")]
    Unsupported { at: String, what: &'static str },
    #[error("the analysis of {at} did not converge")]
    NoFixpoint { at: String },
    #[error("naga rejects the source: {0}")]
    Invalid(String),
}

/// [`prove`] on WGSL source: parsed and validated by naga first (a source naga rejects is
/// [`Unproven::Invalid`]).
pub fn prove_source(source: &str) -> Result<Proven, Unproven> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| Unproven::Invalid(e.emit_to_string(source)))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::all(),
    )
    .validate(&module)
    .map_err(|e| Unproven::Invalid(e.emit_to_string(source)))?;
    prove(&module, &info, source)
}

/// Proves every entry point of `module` (validated into `info`, parsed from `source`, which
/// only locates messages) safe without naga's index checks and division guards; see the module
/// docs.
pub fn prove(module: &Module, info: &ModuleInfo, source: &str) -> Result<Proven, Unproven> {
    let mut p = Prover {
        module,
        info,
        source,
        indices: HashSet::new(),
        divisions: HashSet::new(),
        loops_ended: HashSet::new(),
        loops_open: HashSet::new(),
    };
    for (i, ep) in module.entry_points.iter().enumerate() {
        let fi = info.get_entry_point(i);
        let args = vec![Val::Other; ep.function.arguments.len()];
        p.run(&ep.function, fi, args)?;
    }
    Ok(Proven {
        indices: p.indices.len(),
        divisions: p.divisions.len(),
        loops: p.loops_ended.difference(&p.loops_open).count(),
        unbounded_loops: p.loops_open.len(),
    })
}

/// A counted loop: its counter grows by `step` per pass while `counter < bound`.
struct Counted {
    counter: Handle<naga::LocalVariable>,
    step: i64,
    /// The guard's bound (evaluated at every pass).
    bound: Handle<E>,
    /// The counter type's largest value.
    max: i64,
}

/// The loop (`body`, `continuing`, no `break if`) as a counted loop, if it is one: its body
/// begins (after `Emit`s) with `if (i < b) {} else { break; }` or `if (i >= b) { break; }` on a
/// local `u32` or `i32` counter `i` (what naga makes of `for (…; i < b; i++)`), its continuing
/// block is exactly `i = i + c` with a literal or constant c ≥ 1, and nothing else in the loop stores to `i`
/// or passes its address to a call. Such a loop ends if `i + c` cannot wrap: every pass that
/// does not leave has i < b, so i + c ≤ b − 1 + c, within the type when b ≤ max − c + 1 (always
/// for c = 1); i then grows by c per pass until i ≥ b. (`continue` goes through the continuing
/// block, `break` and `return` only end it sooner; WGSL has no recursion.)
fn counted_loop(
    module: &Module,
    f: &Function,
    body: &Block,
    continuing: &Block,
) -> Option<Counted> {
    let local = |h: Handle<E>| match f.expressions[h] {
        E::LocalVariable(v) => Some(v),
        _ => None,
    };
    let load_of = |h: Handle<E>| match f.expressions[h] {
        E::Load { pointer } => local(pointer),
        _ => None,
    };
    let is_break = |b: &Block| matches!(b.iter().collect::<Vec<_>>()[..], [S::Break]);
    let mut head = body.iter().filter(|s| !matches!(s, S::Emit(_)));
    let Some(S::If {
        condition,
        accept,
        reject,
    }) = head.next()
    else {
        return None;
    };
    let E::Binary { op, left, right } = f.expressions[*condition] else {
        return None;
    };
    let guarded = match op {
        Bin::Less => accept.is_empty() && is_break(reject),
        Bin::GreaterEqual => is_break(accept) && reject.is_empty(),
        _ => false,
    };
    let counter = load_of(left).filter(|_| guarded)?;
    let max = match module.types[f.local_variables[counter].ty].inner {
        TypeInner::Scalar(s) if s.width == 4 && s.kind == ScalarKind::Uint => u32::MAX as i64,
        TypeInner::Scalar(s) if s.width == 4 && s.kind == ScalarKind::Sint => i32::MAX as i64,
        _ => return None,
    };
    // The continuing block: exactly `counter = counter + c`.
    let mut cont = continuing.iter().filter(|s| !matches!(s, S::Emit(_)));
    let (Some(S::Store { pointer, value }), None) = (cont.next(), cont.next()) else {
        return None;
    };
    let E::Binary {
        op: Bin::Add,
        left: l,
        right: r,
    } = f.expressions[*value]
    else {
        return None;
    };
    let literal = match f.expressions[r] {
        E::Literal(l) => l,
        E::Constant(c) => match module.global_expressions[module.constants[c].init] {
            E::Literal(l) => l,
            _ => return None,
        },
        _ => return None,
    };
    let step = match literal {
        Literal::U32(c) => c as i64,
        Literal::I32(c) => c as i64,
        _ => return None,
    };
    let ok = local(*pointer) == Some(counter)
        && load_of(l) == Some(counter)
        && step >= 1
        && !touches(f, body, counter);
    ok.then_some(Counted {
        counter,
        step,
        bound: right,
        max,
    })
}

/// Whether `block` stores to the local `v` or passes its address to a call (nested blocks and
/// loops included).
fn touches(f: &Function, block: &Block, v: Handle<naga::LocalVariable>) -> bool {
    let is_v = |h: Handle<E>| matches!(f.expressions[h], E::LocalVariable(x) if x == v);
    block.iter().any(|st| match st {
        S::Store { pointer, .. } => is_v(*pointer),
        S::Call { arguments, .. } => arguments.iter().any(|&a| is_v(a)),
        S::Atomic { pointer, .. } => is_v(*pointer),
        S::Block(b) => touches(f, b, v),
        S::If { accept, reject, .. } => touches(f, accept, v) || touches(f, reject, v),
        S::Switch { cases, .. } => cases.iter().any(|c| touches(f, &c.body, v)),
        S::Loop {
            body, continuing, ..
        } => touches(f, body, v) || touches(f, continuing, v),
        _ => false,
    })
}

/// An integer interval `lo..=hi` (u32 and i32 values both fit an i64).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Iv {
    lo: i64,
    hi: i64,
}

impl Iv {
    fn exact(x: i64) -> Self {
        Self { lo: x, hi: x }
    }
    fn hull(self, o: Self) -> Self {
        Self {
            lo: self.lo.min(o.lo),
            hi: self.hi.max(o.hi),
        }
    }
}

/// An abstract value: an integer interval, a boolean known or not, or anything else.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Val {
    Int(Iv),
    Bool(Option<bool>),
    Other,
}

impl Val {
    fn join(self, o: Self) -> Self {
        match (self, o) {
            (Val::Int(a), Val::Int(b)) => Val::Int(a.hull(b)),
            (Val::Bool(a), Val::Bool(b)) => Val::Bool(if a == b { a } else { None }),
            _ => Val::Other,
        }
    }
    fn known_bool(self) -> Option<bool> {
        match self {
            Val::Bool(b) => b,
            _ => None,
        }
    }
}

/// The range of a 32-bit integer scalar type (`None`: not one).
fn int_range(inner: &TypeInner) -> Option<Iv> {
    match inner {
        TypeInner::Scalar(s) if s.width == 4 => match s.kind {
            ScalarKind::Uint => Some(Iv {
                lo: 0,
                hi: u32::MAX as i64,
            }),
            ScalarKind::Sint => Some(Iv {
                lo: i32::MIN as i64,
                hi: i32::MAX as i64,
            }),
            _ => None,
        },
        _ => None,
    }
}

/// Whether `inner` is an integer scalar or vector (of any width).
fn is_integer(inner: &TypeInner) -> bool {
    let scalar = match inner {
        TypeInner::Scalar(s) | TypeInner::Vector { scalar: s, .. } => s,
        _ => return false,
    };
    matches!(
        scalar.kind,
        ScalarKind::Uint | ScalarKind::Sint | ScalarKind::AbstractInt
    )
}

/// Anything of type `inner`.
fn top(inner: &TypeInner) -> Val {
    match inner {
        TypeInner::Scalar(s) if s.kind == ScalarKind::Bool => Val::Bool(None),
        _ => int_range(inner).map_or(Val::Other, Val::Int),
    }
}

/// The zero value of `inner`.
fn zero(inner: &TypeInner) -> Val {
    match inner {
        TypeInner::Scalar(s) if s.kind == ScalarKind::Bool => Val::Bool(Some(false)),
        _ if int_range(inner).is_some() => Val::Int(Iv::exact(0)),
        _ => Val::Other,
    }
}

/// `x` as a value of integer type `range`, or the whole type where it may wrap.
fn fit(x: Iv, range: Iv) -> Val {
    if x.lo >= range.lo && x.hi <= range.hi {
        Val::Int(x)
    } else {
        Val::Int(range)
    }
}

/// The abstract values of a function's scalar local variables.
type Locals = Vec<Val>;

fn join_opt(a: Option<Locals>, b: Option<Locals>) -> Option<Locals> {
    match (a, b) {
        (Some(a), Some(b)) => Some(a.iter().zip(&b).map(|(x, y)| x.join(*y)).collect()),
        (a, None) => a,
        (None, b) => b,
    }
}

/// Where control leaves a block: falling through, by `break`, by `continue` (the join of the
/// states of each; `None`: never).
#[derive(Default)]
struct Flow {
    next: Option<Locals>,
    brk: Option<Locals>,
    cont: Option<Locals>,
}

impl Flow {
    fn merge(&mut self, o: Flow) {
        self.next = join_opt(self.next.take(), o.next);
        self.brk = join_opt(self.brk.take(), o.brk);
        self.cont = join_opt(self.cont.take(), o.cont);
    }
}

struct Frame<'a> {
    f: &'a Function,
    fi: &'a FunctionInfo,
    args: Vec<Val>,
    /// Values of the expressions emitted so far (and of call results).
    vals: Vec<Option<Val>>,
    /// Statements (other than `Emit`) analysed so far, and the count when each expression was
    /// emitted: a condition refines a local only if no statement ran between its load and the
    /// test (so the loaded value is still the local's).
    epoch: usize,
    emitted: Vec<usize>,
    ret: Option<Val>,
}

struct Prover<'a> {
    module: &'a Module,
    info: &'a ModuleInfo,
    source: &'a str,
    /// (function address, expression index) proven, for the counts.
    indices: HashSet<(usize, usize)>,
    divisions: HashSet<(usize, usize)>,
    /// (function address, loop statement address) of the loops analysed: proven to end
    /// ([`counted_loop`]) in every call, and not proven in some call.
    loops_ended: HashSet<(usize, usize)>,
    loops_open: HashSet<(usize, usize)>,
}

/// At most this many passes over a loop before the analysis gives up (widening makes every
/// bound change at most twice, so a handful suffice).
const MAX_LOOP_PASSES: usize = 64;

/// Loops of at most this many passes known in advance are analysed pass by pass
/// ([`Prover::unrolled`]).
const MAX_UNROLLED_PASSES: usize = 64;

impl<'a> Prover<'a> {
    /// Analyses one call of `f` with arguments `args`; its return value.
    fn run(
        &mut self,
        f: &'a Function,
        fi: &'a FunctionInfo,
        args: Vec<Val>,
    ) -> Result<Val, Unproven> {
        let mut fr = Frame {
            f,
            fi,
            args,
            vals: vec![None; f.expressions.len()],
            epoch: 0,
            emitted: vec![usize::MAX; f.expressions.len()],
            ret: None,
        };
        let mut locals = Vec::with_capacity(f.local_variables.len());
        for (_, lv) in f.local_variables.iter() {
            let inner = &self.module.types[lv.ty].inner;
            let v = match lv.init {
                Some(h) => self.eval(&mut fr, &[], h)?,
                None => zero(inner),
            };
            locals.push(v);
        }
        self.block(&mut fr, &f.body, locals)?;
        Ok(fr.ret.unwrap_or(Val::Other))
    }

    fn at(&self, fr: &Frame<'_>, h: Handle<E>) -> String {
        let name = fr.f.name.as_deref().unwrap_or("?");
        let span = fr.f.expressions.get_span(h);
        if span.is_defined() {
            let loc = span.location(self.source);
            format!("{name}, line {}", loc.line_number)
        } else {
            name.to_string()
        }
    }

    fn key(fr: &Frame<'_>, index: usize) -> (usize, usize) {
        (fr.f as *const Function as usize, index)
    }

    fn ty(&self, fr: &Frame<'a>, h: Handle<E>) -> &'a TypeInner {
        // The FunctionInfo outlives the frame: its type resolutions are the module's.
        let fi: &'a FunctionInfo = fr.fi;
        fi[h].ty.inner_with(&self.module.types)
    }

    /// The value of `h` at this point: emitted expressions as they were evaluated, the others
    /// (literals, constants, arguments, variables' addresses) computed.
    fn eval(&mut self, fr: &mut Frame<'a>, locals: &[Val], h: Handle<E>) -> Result<Val, Unproven> {
        if fr.f.expressions[h].needs_pre_emit() {
            return self.compute(fr, locals, h);
        }
        match fr.vals[h.index()] {
            Some(v) => Ok(v),
            None => self.compute(fr, locals, h),
        }
    }

    fn const_value(&self, h: Handle<E>) -> Val {
        match self.module.global_expressions[h] {
            E::Literal(l) => literal(l),
            E::ZeroValue(ty) => zero(&self.module.types[ty].inner),
            _ => Val::Other,
        }
    }

    fn compute(
        &mut self,
        fr: &mut Frame<'a>,
        locals: &[Val],
        h: Handle<E>,
    ) -> Result<Val, Unproven> {
        let ty = self.ty(fr, h);
        let v = match fr.f.expressions[h] {
            E::Literal(l) => literal(l),
            E::Constant(c) => self.const_value(self.module.constants[c].init),
            E::ZeroValue(t) => zero(&self.module.types[t].inner),
            E::FunctionArgument(i) => fr.args[i as usize],
            E::Load { pointer } => match fr.f.expressions[pointer] {
                E::LocalVariable(l) if !locals.is_empty() => locals[l.index()],
                _ => top(ty),
            },
            E::Access { base, index } => {
                self.check_index(fr, locals, h, base, index)?;
                match fr.f.expressions[base] {
                    E::Constant(c) => {
                        let i = self.eval(fr, locals, index)?;
                        self.const_element(c, i).unwrap_or_else(|| top(ty))
                    }
                    _ => top(ty),
                }
            }
            E::Binary { op, left, right } => {
                let (a, b) = (self.eval(fr, locals, left)?, self.eval(fr, locals, right)?);
                self.binary(fr, h, ty, op, a, b)?
            }
            E::Unary { op, expr } => match (op, self.eval(fr, locals, expr)?) {
                (UnaryOperator::LogicalNot, Val::Bool(b)) => Val::Bool(b.map(|b| !b)),
                (UnaryOperator::Negate, Val::Int(a)) => match int_range(ty) {
                    Some(r) => fit(
                        Iv {
                            lo: -a.hi,
                            hi: -a.lo,
                        },
                        r,
                    ),
                    None => top(ty),
                },
                _ => top(ty),
            },
            E::Select {
                condition,
                accept,
                reject,
            } => {
                let c = self.eval(fr, locals, condition)?.known_bool();
                let (a, r) = (
                    self.eval(fr, locals, accept)?,
                    self.eval(fr, locals, reject)?,
                );
                match c {
                    Some(true) => a,
                    Some(false) => r,
                    None => a.join(r),
                }
            }
            E::Math {
                fun,
                arg,
                arg1,
                arg2,
                ..
            } => {
                let a = self.eval(fr, locals, arg)?;
                let b = match arg1 {
                    Some(x) => Some(self.eval(fr, locals, x)?),
                    None => None,
                };
                let c = match arg2 {
                    Some(x) => Some(self.eval(fr, locals, x)?),
                    None => None,
                };
                match (fun, a, b, c) {
                    (MathFunction::Min, Val::Int(a), Some(Val::Int(b)), _) => Val::Int(Iv {
                        lo: a.lo.min(b.lo),
                        hi: a.hi.min(b.hi),
                    }),
                    (MathFunction::Max, Val::Int(a), Some(Val::Int(b)), _) => Val::Int(Iv {
                        lo: a.lo.max(b.lo),
                        hi: a.hi.max(b.hi),
                    }),
                    (MathFunction::Clamp, Val::Int(a), Some(Val::Int(lo)), Some(Val::Int(hi))) => {
                        Val::Int(Iv {
                            lo: a.lo.max(lo.lo).min(hi.hi),
                            hi: a.hi.min(hi.hi).max(lo.lo),
                        })
                    }
                    _ => top(ty),
                }
            }
            E::As { expr, .. } => match (self.eval(fr, locals, expr)?, int_range(ty)) {
                (Val::Int(a), Some(r)) => fit(a, r),
                (Val::Bool(b), Some(_)) => Val::Int(match b {
                    Some(b) => Iv::exact(b as i64),
                    None => Iv { lo: 0, hi: 1 },
                }),
                _ => top(ty),
            },
            E::CallResult(_) => fr.vals[h.index()].unwrap_or_else(|| top(ty)),
            _ => top(ty),
        };
        if !fr.f.expressions[h].needs_pre_emit() {
            fr.vals[h.index()] = Some(v);
            fr.emitted[h.index()] = fr.epoch;
        }
        Ok(v)
    }

    fn binary(
        &mut self,
        fr: &Frame<'a>,
        h: Handle<E>,
        ty: &TypeInner,
        op: Bin,
        a: Val,
        b: Val,
    ) -> Result<Val, Unproven> {
        if let (Val::Bool(x), Val::Bool(y)) = (a, b) {
            return Ok(Val::Bool(match op {
                Bin::LogicalAnd => match (x, y) {
                    (Some(false), _) | (_, Some(false)) => Some(false),
                    (Some(true), Some(true)) => Some(true),
                    _ => None,
                },
                Bin::LogicalOr => match (x, y) {
                    (Some(true), _) | (_, Some(true)) => Some(true),
                    (Some(false), Some(false)) => Some(false),
                    _ => None,
                },
                Bin::Equal => x.zip(y).map(|(x, y)| x == y),
                Bin::NotEqual => x.zip(y).map(|(x, y)| x != y),
                _ => None,
            }));
        }
        let (Val::Int(x), Val::Int(y)) = (a, b) else {
            if matches!(op, Bin::Divide | Bin::Modulo) && is_integer(ty) {
                return Err(Unproven::Division {
                    at: self.at(fr, h),
                    lo: i64::MIN,
                    hi: i64::MAX,
                });
            }
            return Ok(top(ty));
        };
        let cmp = |t: bool, f: bool| {
            Val::Bool(if t {
                Some(true)
            } else if f {
                Some(false)
            } else {
                None
            })
        };
        let r = int_range(ty);
        Ok(match op {
            Bin::Less => cmp(x.hi < y.lo, x.lo >= y.hi),
            Bin::LessEqual => cmp(x.hi <= y.lo, x.lo > y.hi),
            Bin::Greater => cmp(x.lo > y.hi, x.hi <= y.lo),
            Bin::GreaterEqual => cmp(x.lo >= y.hi, x.hi < y.lo),
            Bin::Equal => cmp(x.lo == x.hi && x == y, x.hi < y.lo || y.hi < x.lo),
            Bin::NotEqual => cmp(x.hi < y.lo || y.hi < x.lo, x.lo == x.hi && x == y),
            Bin::Add => fit(
                Iv {
                    lo: x.lo + y.lo,
                    hi: x.hi + y.hi,
                },
                r.unwrap_or(x),
            ),
            Bin::Subtract => fit(
                Iv {
                    lo: x.lo - y.hi,
                    hi: x.hi - y.lo,
                },
                r.unwrap_or(x),
            ),
            Bin::Multiply => {
                // Products of 32-bit values fit an i128; outside the type they wrap.
                let p = [x.lo, x.hi].map(|a| [y.lo, y.hi].map(|b| a as i128 * b as i128));
                let (lo, hi) = (p.iter().flatten().min(), p.iter().flatten().max());
                let range = r.unwrap_or(x);
                match (lo, hi) {
                    (Some(&lo), Some(&hi)) if lo >= range.lo as i128 && hi <= range.hi as i128 => {
                        Val::Int(Iv {
                            lo: lo as i64,
                            hi: hi as i64,
                        })
                    }
                    _ => Val::Int(range),
                }
            }
            Bin::Divide | Bin::Modulo => {
                let signed_overflow = x.lo <= i32::MIN as i64 && y.lo <= -1 && y.hi >= -1;
                if (y.lo <= 0 && y.hi >= 0) || signed_overflow {
                    return Err(Unproven::Division {
                        at: self.at(fr, h),
                        lo: y.lo,
                        hi: y.hi,
                    });
                }
                self.divisions.insert(Self::key(fr, h.index()));
                match (op, r) {
                    // Unsigned (or non-negative) operands only; signed ones: the type's range.
                    (Bin::Divide, Some(_)) if x.lo >= 0 && y.lo > 0 => Val::Int(Iv {
                        lo: x.lo / y.hi,
                        hi: x.hi / y.lo,
                    }),
                    (Bin::Modulo, Some(_)) if x.lo >= 0 && y.lo > 0 => Val::Int(Iv {
                        lo: 0,
                        hi: x.hi.min(y.hi - 1),
                    }),
                    (_, Some(r)) => Val::Int(r),
                    _ => Val::Other,
                }
            }
            Bin::And if x.lo >= 0 && y.lo >= 0 => Val::Int(Iv {
                lo: 0,
                hi: x.hi.min(y.hi),
            }),
            Bin::ShiftRight if x.lo >= 0 && y.lo == y.hi && (0..32).contains(&y.lo) => {
                Val::Int(Iv {
                    lo: x.lo >> y.lo,
                    hi: x.hi >> y.lo,
                })
            }
            _ => r.map_or(Val::Other, Val::Int),
        })
    }

    fn check_index(
        &mut self,
        fr: &mut Frame<'a>,
        locals: &[Val],
        h: Handle<E>,
        base: Handle<E>,
        index: Handle<E>,
    ) -> Result<(), Unproven> {
        let bty = self.ty(fr, base);
        if let TypeInner::BindingArray { .. } = bty {
            return Err(Unproven::Unsupported {
                at: self.at(fr, h),
                what: "a binding array",
            });
        }
        // Buffers: the driver's robust buffer access (module docs).
        if matches!(
            bty.pointer_space(),
            Some(naga::AddressSpace::Storage { .. } | naga::AddressSpace::Uniform)
        ) {
            return Ok(());
        }
        let len = match bty.indexable_length(self.module) {
            Ok(naga::proc::IndexableLength::Known(n)) => n,
            _ => {
                return Err(Unproven::Unsupported {
                    at: self.at(fr, h),
                    what: "an index into a value of unknown length",
                });
            }
        };
        let iv = match self.eval(fr, locals, index)? {
            Val::Int(iv) => iv,
            _ => Iv {
                lo: i64::MIN,
                hi: i64::MAX,
            },
        };
        if iv.lo < 0 || iv.hi >= len as i64 {
            return Err(Unproven::Index {
                at: self.at(fr, h),
                lo: iv.lo,
                hi: iv.hi,
                len,
            });
        }
        self.indices.insert(Self::key(fr, h.index()));
        Ok(())
    }

    /// `locals` narrowed by `cond` being `truth` (`None`: it cannot be), at the `if` that is
    /// statement number `at` of the frame.
    fn refine(
        &mut self,
        fr: &mut Frame<'a>,
        mut locals: Locals,
        cond: Handle<E>,
        truth: bool,
        at: usize,
    ) -> Result<Option<Locals>, Unproven> {
        match fr.f.expressions[cond] {
            E::Unary {
                op: UnaryOperator::LogicalNot,
                expr,
            } => return self.refine(fr, locals, expr, !truth, at),
            E::Binary {
                op: Bin::LogicalAnd,
                left,
                right,
            } if truth => {
                let Some(l) = self.refine(fr, locals, left, true, at)? else {
                    return Ok(None);
                };
                return self.refine(fr, l, right, true, at);
            }
            E::Binary { op, left, right } => {
                let E::Load { pointer } = fr.f.expressions[left] else {
                    return Ok(Some(locals));
                };
                let E::LocalVariable(var) = fr.f.expressions[pointer] else {
                    return Ok(Some(locals));
                };
                // Loaded by the `Emit`s just before this `if` (statement `at`).
                if fr.emitted[left.index()] != at - 1 {
                    return Ok(Some(locals));
                }
                let (Val::Int(k), Val::Int(b)) =
                    (locals[var.index()], self.eval(fr, &locals, right)?)
                else {
                    return Ok(Some(locals));
                };
                // k op b is `truth`: k < b ⇔ k ≤ b.hi − 1 at best, and so on.
                let (lo, hi) = match (op, truth) {
                    (Bin::Less, true) | (Bin::GreaterEqual, false) => (k.lo, k.hi.min(b.hi - 1)),
                    (Bin::Less, false) | (Bin::GreaterEqual, true) => (k.lo.max(b.lo), k.hi),
                    (Bin::LessEqual, true) | (Bin::Greater, false) => (k.lo, k.hi.min(b.hi)),
                    (Bin::LessEqual, false) | (Bin::Greater, true) => (k.lo.max(b.lo + 1), k.hi),
                    _ => (k.lo, k.hi),
                };
                if lo > hi {
                    return Ok(None);
                }
                locals[var.index()] = Val::Int(Iv { lo, hi });
            }
            _ => {}
        }
        Ok(Some(locals))
    }

    fn block(
        &mut self,
        fr: &mut Frame<'a>,
        block: &'a Block,
        mut locals: Locals,
    ) -> Result<Flow, Unproven> {
        let mut flow = Flow::default();
        for stmt in block.iter() {
            if !matches!(stmt, S::Emit(_)) {
                fr.epoch += 1;
            }
            match stmt {
                S::Emit(range) => {
                    for h in range.clone() {
                        self.compute(fr, &locals, h)?;
                    }
                }
                S::Block(b) => {
                    let inner = self.block(fr, b, locals)?;
                    flow.brk = join_opt(flow.brk.take(), inner.brk);
                    flow.cont = join_opt(flow.cont.take(), inner.cont);
                    match inner.next {
                        Some(l) => locals = l,
                        None => return Ok(flow),
                    }
                }
                S::If {
                    condition,
                    accept,
                    reject,
                } => {
                    let c = self.eval(fr, &locals, *condition)?.known_bool();
                    let at = fr.epoch;
                    let mut out = Flow::default();
                    if c != Some(false)
                        && let Some(l) = self.refine(fr, locals.clone(), *condition, true, at)?
                    {
                        out.merge(self.block(fr, accept, l)?);
                    }
                    if c != Some(true)
                        && let Some(l) = self.refine(fr, locals.clone(), *condition, false, at)?
                    {
                        out.merge(self.block(fr, reject, l)?);
                    }
                    flow.brk = join_opt(flow.brk.take(), out.brk);
                    flow.cont = join_opt(flow.cont.take(), out.cont);
                    match out.next {
                        Some(l) => locals = l,
                        None => return Ok(flow),
                    }
                }
                S::Switch { cases, .. } => {
                    let mut next = None;
                    for case in cases {
                        if case.fall_through {
                            return Err(self.unsupported(fr, "a switch case that falls through"));
                        }
                        let inner = self.block(fr, &case.body, locals.clone())?;
                        // `break` in a switch leaves the switch.
                        next = join_opt(next, join_opt(inner.next, inner.brk));
                        flow.cont = join_opt(flow.cont.take(), inner.cont);
                    }
                    match next {
                        Some(l) => locals = l,
                        None => return Ok(flow),
                    }
                }
                S::Loop {
                    body,
                    continuing,
                    break_if,
                } => {
                    if break_if.is_some() {
                        return Err(self.unsupported(fr, "a loop with `break if`"));
                    }
                    let counted = counted_loop(self.module, fr.f, body, continuing);
                    let passes = match &counted {
                        Some(c) => self.known_passes(fr, c, &locals)?,
                        None => None,
                    };
                    let after = match passes {
                        Some(n) => self.unrolled(fr, body, continuing, locals, n)?,
                        None => self.fixpoint(fr, body, continuing, locals)?,
                    };
                    // Whether it ends: a counted loop whose bound (its value over every pass,
                    // from the fixpoint's last pass) leaves the counter room for its step.
                    let ends = match counted {
                        Some(c) if c.step == 1 => true,
                        Some(c) => {
                            // Emitted: its value at the last pass; else a literal, constant or
                            // argument, which reads no local.
                            let b = match fr.vals[c.bound.index()] {
                                Some(v) => v,
                                None if fr.f.expressions[c.bound].needs_pre_emit() => {
                                    self.eval(fr, &[], c.bound)?
                                }
                                None => Val::Other,
                            };
                            matches!(b, Val::Int(b) if b.hi <= c.max - c.step + 1)
                        }
                        None => false,
                    };
                    let key = Self::key(fr, stmt as *const S as usize);
                    if ends {
                        self.loops_ended.insert(key);
                    } else {
                        self.loops_open.insert(key);
                    }
                    match after {
                        Some(l) => locals = l,
                        None => return Ok(flow),
                    }
                }
                S::Break => {
                    flow.brk = join_opt(flow.brk.take(), Some(locals));
                    return Ok(flow);
                }
                S::Continue => {
                    flow.cont = join_opt(flow.cont.take(), Some(locals));
                    return Ok(flow);
                }
                S::Return { value } => {
                    if let Some(v) = value {
                        let v = self.eval(fr, &locals, *v)?;
                        fr.ret = Some(fr.ret.map_or(v, |r| r.join(v)));
                    }
                    return Ok(flow);
                }
                S::Kill => return Ok(flow),
                S::ControlBarrier(_) | S::MemoryBarrier(_) => {}
                S::Store { pointer, value } => {
                    let v = self.eval(fr, &locals, *value)?;
                    if let E::LocalVariable(var) = fr.f.expressions[*pointer] {
                        locals[var.index()] = v;
                    }
                }
                S::Call {
                    function,
                    arguments,
                    result,
                } => {
                    let mut args = Vec::with_capacity(arguments.len());
                    for &a in arguments {
                        args.push(self.eval(fr, &locals, a)?);
                        // A local passed by address may be written by the callee.
                        if let E::LocalVariable(var) = fr.f.expressions[a] {
                            let ty = &self.module.types[fr.f.local_variables[var].ty].inner;
                            locals[var.index()] = top(ty);
                        }
                    }
                    let callee = &self.module.functions[*function];
                    let info: &'a ModuleInfo = self.info;
                    let r = self.run(callee, &info[*function], args)?;
                    if let Some(res) = result {
                        fr.vals[res.index()] = Some(r);
                    }
                }
                S::WorkGroupUniformLoad { result, .. } => {
                    let ty = self.ty(fr, *result);
                    fr.vals[result.index()] = Some(top(ty));
                }
                S::Atomic { result, .. } => {
                    if let Some(res) = result {
                        let ty = self.ty(fr, *res);
                        fr.vals[res.index()] = Some(top(ty));
                    }
                }
                S::ImageStore { .. } => {}
                _ => {
                    return Err(
                        self.unsupported(fr, "a statement kind (ray queries, subgroups, ...)")
                    );
                }
            }
        }
        flow.next = Some(locals);
        Ok(flow)
    }

    fn unsupported(&self, fr: &Frame<'_>, what: &'static str) -> Unproven {
        Unproven::Unsupported {
            at: fr.f.name.clone().unwrap_or_default(),
            what,
        }
    }

    /// The loop's state after it: its body and continuing block analysed from `entry` until
    /// the state at the loop's head no longer grows (bounds that keep growing are widened to
    /// their type's range), the states at its `break`s joined.
    fn fixpoint(
        &mut self,
        fr: &mut Frame<'a>,
        body: &'a Block,
        continuing: &'a Block,
        entry: Locals,
    ) -> Result<Option<Locals>, Unproven> {
        let mut head = entry.clone();
        let mut exits = None;
        for pass in 0..MAX_LOOP_PASSES {
            let b = self.block(fr, body, head.clone())?;
            exits = join_opt(exits, b.brk);
            let mut back = None;
            if let Some(l) = join_opt(b.next, b.cont) {
                let c = self.block(fr, continuing, l)?;
                back = c.next;
            }
            let new_head = join_opt(Some(entry.clone()), back).expect("entry is Some");
            if new_head == head {
                return Ok(exits);
            }
            head = if pass < 2 {
                new_head
            } else {
                self.widen(fr, &head, &new_head)
            };
        }
        Err(Unproven::NoFixpoint {
            at: fr.f.name.clone().unwrap_or_default(),
        })
    }

    /// How many passes a counted loop makes, where that is known before it runs and at most
    /// [`MAX_UNROLLED_PASSES`]: its counter's value on entry is exact, and so is its bound, a
    /// literal, constant or argument (which no pass can change); the last pass is the one that
    /// leaves.
    fn known_passes(
        &mut self,
        fr: &mut Frame<'a>,
        c: &Counted,
        entry: &[Val],
    ) -> Result<Option<usize>, Unproven> {
        if !matches!(
            fr.f.expressions[c.bound],
            E::Literal(_) | E::Constant(_) | E::FunctionArgument(_)
        ) {
            return Ok(None);
        }
        let (Val::Int(i0), Val::Int(b)) = (entry[c.counter.index()], self.eval(fr, &[], c.bound)?)
        else {
            return Ok(None);
        };
        if i0.lo != i0.hi || b.lo != b.hi {
            return Ok(None);
        }
        let trips = if b.lo > i0.lo {
            (b.lo - i0.lo + c.step - 1) / c.step
        } else {
            0
        };
        Ok(usize::try_from(trips + 1)
            .ok()
            .filter(|&n| n <= MAX_UNROLLED_PASSES))
    }

    /// The loop's state after it, analysed pass by pass from `entry` for at most `passes`
    /// passes, each from the state the previous one left at the loop's head (not joined with
    /// the earlier ones): a loop over a short literal range, e.g. the feather groups, is analysed
    /// with its counter exact in every pass, as if written out. Where some pass would still go
    /// round, the fixpoint from `entry` (which covers every pass) decides instead.
    fn unrolled(
        &mut self,
        fr: &mut Frame<'a>,
        body: &'a Block,
        continuing: &'a Block,
        entry: Locals,
        passes: usize,
    ) -> Result<Option<Locals>, Unproven> {
        let mut head = Some(entry.clone());
        let mut exits = None;
        for _ in 0..passes {
            let Some(h) = head.take() else { break };
            let b = self.block(fr, body, h)?;
            exits = join_opt(exits, b.brk);
            if let Some(l) = join_opt(b.next, b.cont) {
                head = self.block(fr, continuing, l)?.next;
            }
        }
        if head.is_some() {
            return self.fixpoint(fr, body, continuing, entry);
        }
        Ok(exits)
    }

    /// Element(s) `index` of the constant array `c` (`None`: not an array of known elements).
    fn const_element(&self, c: Handle<naga::Constant>, index: Val) -> Option<Val> {
        let E::Compose { ref components, .. } =
            self.module.global_expressions[self.module.constants[c].init]
        else {
            return None;
        };
        let Val::Int(iv) = index else { return None };
        let (lo, hi) = (usize::try_from(iv.lo).ok()?, usize::try_from(iv.hi).ok()?);
        components
            .get(lo..=hi)?
            .iter()
            .map(|&e| self.const_value(e))
            .reduce(Val::join)
    }

    fn widen(&self, fr: &Frame<'_>, old: &[Val], new: &[Val]) -> Locals {
        old.iter()
            .zip(new)
            .zip(fr.f.local_variables.iter())
            .map(|((&o, &n), (_, lv))| match (o, n) {
                (Val::Int(o), Val::Int(n)) if o != n => {
                    let r = int_range(&self.module.types[lv.ty].inner).unwrap_or(n);
                    Val::Int(Iv {
                        lo: if n.lo < o.lo { r.lo } else { n.lo },
                        hi: if n.hi > o.hi { r.hi } else { n.hi },
                    })
                }
                _ => o.join(n),
            })
            .collect()
    }
}

fn literal(l: Literal) -> Val {
    match l {
        Literal::U32(x) => Val::Int(Iv::exact(x as i64)),
        Literal::I32(x) => Val::Int(Iv::exact(x as i64)),
        Literal::Bool(b) => Val::Bool(Some(b)),
        _ => Val::Other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `body` as the compute entry point `main` of a module with a private array `a` of 4 and a
    /// uniform `n`, proven.
    fn proof(decls: &str, body: &str) -> Result<Proven, Unproven> {
        let src = format!(
            "var<private> a: array<f32, 4>;\n@group(0) @binding(0) var<uniform> n: u32;\n{decls}\n\
             @compute @workgroup_size(1)\nfn main() {{\n{body}\n}}\n"
        );
        prove_source(&src)
    }

    #[test]
    fn literal_arguments_in_range_are_proven_and_out_of_range_ones_are_not() {
        let f = "fn f(i: u32) { a[i] = 1.0; }";
        assert_eq!(
            proof(f, "f(0u); f(3u);").map(|p| p.indices),
            Ok(1),
            "one index expression, proven in both calls"
        );
        assert!(matches!(
            proof(f, "f(1u); f(4u);"),
            Err(Unproven::Index {
                lo: 4,
                hi: 4,
                len: 4,
                ..
            })
        ));
    }

    #[test]
    fn loop_counters_are_bounded_by_their_guard() {
        assert_eq!(
            proof("", "for (var i = 0u; i < 4u; i++) { a[i] = 0.0; }").map(|p| p.indices),
            Ok(1)
        );
        // Over a literal range the loop is analysed pass by pass: the pass that fails names
        // its index.
        assert!(matches!(
            proof("", "for (var i = 0u; i < 5u; i++) { a[i] = 0.0; }"),
            Err(Unproven::Index { lo: 4, hi: 4, .. })
        ));
        // A bound read from a buffer is any u32: the index is not proven.
        assert!(matches!(
            proof("", "for (var i = 0u; i < n; i++) { a[i] = 0.0; }"),
            Err(Unproven::Index { .. })
        ));
        assert!(proof("", "for (var i = 0u; i < n; i++) { a[i % 4u] = 0.0; }").is_ok());
        // Offsets of a counter: `k0 + i` within the array only when both are bounded.
        let f = "fn g(k0: u32, m: u32) { for (var i = 0u; i < m; i++) { a[k0 + i] = 0.0; } }";
        assert!(proof(f, "g(1u, 3u); g(0u, 4u);").is_ok());
        assert!(matches!(
            proof(f, "g(2u, 3u);"),
            Err(Unproven::Index { lo: 4, hi: 4, .. })
        ));
        // A bound the analysis knows only as an interval: the fixpoint's joined counter.
        let f = "fn g(k0: u32, m: u32) { for (var i = 0u; i < m; i++) { a[k0 + i] = 0.0; } }\n\
                 fn h(m: u32) { g(1u, m); }";
        assert!(matches!(
            proof(
                f,
                "for (var j = 0u; j < n; j++) { h(select(2u, 4u, n > 7u)); }"
            ),
            Err(Unproven::Index { lo: 1, hi: 4, .. })
        ));
    }

    #[test]
    fn table_entries_at_a_counter_are_that_entry() {
        // The feather groups' loops: arguments read from constant tables at a loop counter.
        let f = "const T = array<u32, 3>(0u, 2u, 1u);\n\
                 const L = array<u32, 3>(2u, 4u, 4u);\n\
                 fn g(first: u32, last: u32) { for (var j = first; j < last; j++) { a[j - first] = 0.0; } }";
        assert!(proof(f, "for (var k = 0u; k < 3u; k++) { g(T[k], L[k]); }").is_ok());
        // The same table over a range it exceeds, and an entry that overruns `a`.
        assert!(matches!(
            proof(f, "for (var k = 0u; k < 4u; k++) { g(T[k], L[k]); }"),
            Err(Unproven::Index {
                lo: 3,
                hi: 3,
                len: 3,
                ..
            })
        ));
        let f = f.replace(
            "L = array<u32, 3>(2u, 4u, 4u)",
            "L = array<u32, 3>(2u, 4u, 6u)",
        );
        assert!(matches!(
            proof(&f, "for (var k = 0u; k < 3u; k++) { g(T[k], L[k]); }"),
            Err(Unproven::Index {
                lo: 4,
                hi: 4,
                len: 4,
                ..
            })
        ));
        // At a counter known only as an interval, the hull of the entries it may select.
        assert!(matches!(
            proof(
                f.as_str(),
                "for (var k = 0u; k < n % 3u; k++) { a[T[k] + 3u] = 0.0; }"
            ),
            Err(Unproven::Index { lo: 3, hi: 5, .. })
        ));
    }

    #[test]
    fn counters_of_other_loops_are_bounded_by_their_fixpoint() {
        // A step of 2 from 0 under 4: 0 and 2, then the widened bound capped by the guard.
        assert!(proof("", "for (var i = 0u; i < 4u; i += 2u) { a[i] = 0.0; }").is_ok());
        // A counter reset in the body stays under its guard.
        assert!(proof("", "for (var i = 0u; i < 4u; i++) { a[i] = 0.0; i = 0u; }").is_ok());
        // A `loop` whose break is not at its head: the store after the test sees i + 1 ≤ 4.
        let body = "var i = 0u; loop { if (i >= 4u) { break; } i++; a[i] = 0.0; }";
        assert!(matches!(
            proof("", body),
            Err(Unproven::Index { hi: 4, .. })
        ));
        let body = "var i = 0u; loop { if (i >= 3u) { break; } i++; a[i] = 0.0; }";
        assert!(proof("", body).is_ok());
        // A counter whose address goes to a call, which may write anything into it.
        let f = "fn z(p: ptr<function, u32>) { *p = 9u; }";
        assert!(matches!(
            proof(f, "for (var i = 0u; i < 4u; i++) { z(&i); a[i] = 0.0; }"),
            Err(Unproven::Index { .. })
        ));
    }

    #[test]
    fn dead_branches_are_skipped_and_live_ones_refine_the_state() {
        // The generated schedule passes parent -1 for the root: its branch never runs.
        let f = "fn g(p: i32) { if (p >= 0) { a[p] = 1.0; } }";
        assert!(proof(f, "g(-1); g(2);").is_ok());
        assert!(matches!(proof(f, "g(4);"), Err(Unproven::Index { .. })));
        // A local clamped by a condition on itself.
        let body = "var i = n; if (i < 4u) { a[i] = 1.0; }";
        assert!(proof("", body).is_ok());
        let body = "var i = n; if (i <= 4u) { a[i] = 1.0; }";
        assert!(matches!(
            proof("", body),
            Err(Unproven::Index { hi: 4, .. })
        ));
        // A test of an older value of the local says nothing of its current one.
        let body = "var i = n; let old = i; i = 100u; if (old < 4u) { a[i] = 1.0; }";
        assert!(matches!(
            proof("", body),
            Err(Unproven::Index { lo: 100, .. })
        ));
        let body = "var i = 0u; let old = i; i = n; if (old < 4u) { a[i] = 1.0; }";
        assert!(matches!(proof("", body), Err(Unproven::Index { .. })));
    }

    #[test]
    fn private_globals_and_buffer_values_are_unbounded() {
        let decls = "var<private> c: u32;";
        assert!(matches!(
            proof(decls, "c = 1u; a[c] = 1.0;"),
            Err(Unproven::Index { .. })
        ));
        assert!(matches!(
            proof("", "a[n] = 1.0;"),
            Err(Unproven::Index { .. })
        ));
        // Vectors and matrices indexed by value are checked too.
        assert!(matches!(
            proof("", "let v = vec4<f32>(1.0); a[0] = v[n];"),
            Err(Unproven::Index { len: 4, .. })
        ));
        assert!(proof("", "let v = vec4<f32>(1.0); a[0] = v[n & 3u];").is_ok());
    }

    #[test]
    fn buffer_indices_are_left_to_robust_buffer_access() {
        let decls = "@group(0) @binding(1) var<storage, read_write> s: array<f32>;";
        assert_eq!(
            proof(decls, "s[n] = 1.0;"),
            Ok(Proven::default()),
            "no index of a non-buffer value"
        );
    }

    #[test]
    fn divisors_must_exclude_zero() {
        assert_eq!(proof("", "a[0] = f32(n / 4u);").map(|p| p.divisions), Ok(1));
        assert!(matches!(
            proof("", "a[0] = f32(4u / n);"),
            Err(Unproven::Division { lo: 0, .. })
        ));
        assert!(matches!(
            proof("", "let m = i32(n); a[0] = f32(m % (m - m));"),
            Err(Unproven::Division { .. })
        ));
        // Integer vectors: not analysed, so not proven.
        assert!(matches!(
            proof(
                "",
                "let d = vec2<u32>(n); a[0] = f32((vec2<u32>(4u) / d).x);"
            ),
            Err(Unproven::Division { .. })
        ));
        // i32::MIN / -1 overflows.
        assert!(matches!(
            proof("", "let m = i32(n); a[0] = f32(m / -1);"),
            Err(Unproven::Division { lo: -1, hi: -1, .. })
        ));
    }

    #[test]
    fn every_flight_kernel_of_the_bundled_birds_is_proven() {
        use crate::farm::gpu::Kernel;
        use crate::farm::gpu::shaders::batch_module_source_with;
        let load = |bird: &str| {
            let path = format!("{}/scenes/birds/{bird}.toml", env!("CARGO_MANIFEST_DIR"));
            crate::scene::load_flyer(std::path::Path::new(&path)).expect("bird loads")
        };
        // The bald ibis (rigid plates, prescribed wingbeat) has skeleton kernels only.
        let ibis = load("bald_ibis");
        let skeleton =
            batch_module_source_with(&ibis.model, None, 8, Kernel::Invocations).expect("source");
        let p = prove_source(&skeleton).unwrap_or_else(|e| panic!("bald ibis skeleton: {e}"));
        assert_eq!(p.unbounded_loops, 0, "bald ibis skeleton: {p:?}");
        for bird in ["eagle", "raven", "sparrow"] {
            let flyer = load(bird);
            let pack = crate::farm::pack_flight::pack_flyer(&flyer).expect("bird packs");
            for wg in [8, 64] {
                let src =
                    batch_module_source_with(&flyer.model, Some(&pack), wg, Kernel::Invocations)
                        .expect("source");
                let p = prove_source(&src).unwrap_or_else(|e| panic!("{bird}: {e}"));
                assert!(p.indices > 100, "{bird}: {p:?}");
                assert!(p.loops > 10 && p.unbounded_loops == 0, "{bird}: {p:?}");
            }
            let skeleton = batch_module_source_with(&flyer.model, None, 8, Kernel::Invocations)
                .expect("source");
            let p = prove_source(&skeleton).unwrap_or_else(|e| panic!("{bird} skeleton: {e}"));
            assert_eq!(p.unbounded_loops, 0, "{bird} skeleton: {p:?}");
            // The workgroup kernel: its lane (a private global, any u32) only picks a lane's
            // first feather modulo LANES, and the loop's guard bounds the rest.
            let lanes = batch_module_source_with(&flyer.model, Some(&pack), 8, Kernel::Lanes)
                .expect("source");
            let p = prove_source(&lanes).unwrap_or_else(|e| panic!("{bird} lanes: {e}"));
            assert_eq!(p.unbounded_loops, 0, "{bird} lanes: {p:?}");
        }
    }

    /// (loops proven to end, loops not) of `body`.
    fn loops(decls: &str, body: &str) -> (usize, usize) {
        let p = proof(decls, body).expect("indices proven");
        (p.loops, p.unbounded_loops)
    }

    #[test]
    fn counted_loops_are_proven_to_end_and_others_are_not() {
        // `for` with `i++` under any bound, u32 or i32, nested too; `if (i >= b) { break; }`.
        assert_eq!(
            loops("", "for (var i = 0u; i < n; i++) { a[i % 4u] = 0.0; }"),
            (1, 0)
        );
        let body =
            "for (var i = 0; i < i32(n); i++) { for (var j = 0u; j < 4u; j++) { a[j] = 0.0; } }";
        assert_eq!(loops("", body), (2, 0));
        let body =
            "var i = 0u; loop { if (i >= n) { break; } a[i % 4u] = 0.0; continuing { i++; } }";
        assert_eq!(loops("", body), (1, 0));
        // A bare `loop` (its break elsewhere), a decrement, a counter reset in the body or
        // written through its address: not proven.
        let body = "var i = 0u; loop { if (i >= 4u) { break; } i++; a[i % 4u] = 0.0; }";
        assert_eq!(loops("", body), (0, 1));
        // A step of 2: proven where the bound leaves room for it (i < 4u), not under any u32.
        assert_eq!(
            loops("", "for (var i = 0u; i < 4u; i += 2u) { a[i] = 0.0; }"),
            (1, 0)
        );
        assert_eq!(
            loops("", "for (var i = 0u; i < n; i += 2u) { a[i % 4u] = 0.0; }"),
            (0, 1)
        );
        assert_eq!(
            loops("", "for (var i = 4u; i > 0u; i--) { a[i % 4u] = 0.0; }"),
            (0, 1)
        );
        assert_eq!(
            loops("", "for (var i = 0u; i < 4u; i++) { a[i] = 0.0; i = 0u; }"),
            (0, 1)
        );
        let f = "fn z(p: ptr<function, u32>) { *p = 0u; }";
        assert_eq!(
            loops(
                f,
                "for (var i = 0u; i < 4u; i++) { z(&i); a[i % 4u] = 0.0; }"
            ),
            (0, 1)
        );
        // A loop in a function counts once, however often it is called; one in a branch that
        // never runs, or in a function never called, does not count (it cannot run).
        let f = "fn g() { for (var i = 0u; i < 4u; i++) { a[i] = 0.0; } }";
        assert_eq!(loops(f, "g(); g();"), (1, 0));
        assert_eq!(loops(f, "if (false) { loop { a[0] = 0.0; } }"), (0, 0));
        // The step's room is checked in every call: `h(4u)` proves, `h(n)` does not.
        let f = "fn h(b: u32) { for (var i = 0u; i < b; i += 3u) { a[i % 4u] = 0.0; } }";
        assert_eq!(loops(f, "h(4u);"), (1, 0));
        assert_eq!(loops(f, "h(4u); h(n);"), (0, 1));
    }
}
