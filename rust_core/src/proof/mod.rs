//! Proven tubes: sound enclosures of a skill's closed loop under bounded noise, and chains of
//! legs proven on pieces of X0 — a deterministic guarantee under the model (every start in X0,
//! every noise sequence with `|ν_t| ≤ V` componentwise, exact dynamics, discrete-time labels).
//! Method, measurements and commands: `docs/proven.md`.
//!
//! # What is shown
//!
//! With `g` the closed loop of one skill (observation → normalisation → MLP → post-processing →
//! scaling → `Proj_U` → exact unicycle step), sets with `P_0 ⊇ X0` and
//! `P_{t+1} ⊇ g(P_t) ⊕ [−V, V]³` contain every trajectory (induction), and the guards checked on
//! them hold on every trajectory. Each `P_t` is a union of pieces ([`piece::Piece`]), each a
//! zonotope in its own start symbols, exact noise symbols and error symbols, never merged.
//!
//! # Files
//!
//! - [`round`]: the floating-point argument and its margins.
//! - [`affine`]: affine forms over a step's variables and their arithmetic.
//! - [`relax`]: ReLU (DeepZ, Singh et al., NeurIPS 2018), `tanh`, `clip`.
//! - [`trig`]: `cos`, `sin`, `sinc` with Lagrange remainders.
//! - [`closed_loop`]: one skill's closed loop on affine forms ([`ProvableSkill`]).
//! - [`interval`]: interval scalars and matrices with outward rounding.
//! - [`lipschitz`]: local Lipschitz bounds of the closed-loop step over boxes and sets (step
//!   mode's Theorem 2).
//! - [`piece`]: pieces, substitution of a trajectory's own start and noise, projection.
//! - [`tube`]: chains of legs on pieces with bisection within a budget ([`prove_chain`]).
//! - [`strategy`]: a scenario's strategy by region names ([`prove_strategy`]).
//! - [`error`]: the error type, [`ProofError`].
//!
//! # Soundness, floating point included
//!
//! The enclosures are of the closed loop in **real arithmetic** with the skill's `f64` weights
//! (the `f32` file values widened exactly) and the stored normalisation statistics: each affine
//! form `c + d·δ + e·η ± r` computed by the engine satisfies, for every `δ` in the piece's
//! zonotope and every `η ∈ [−1, 1]^m`, that the exact real value lies in the form's interval.
//!
//! 1. *Linear operations* ([`affine::lincomb`]): each coefficient is a sum of `n` products
//!    computed in `f64`; its error is at most `γ_n` times the sum of the magnitudes of the terms
//!    (Higham's bound), and the sum of those errors weighted by the symbols' bounds is added to
//!    `r` with margins that also cover the rounding of the bound itself and underflow
//!    ([`round::err_bound`]). Constants that are not `f64` values (`1/√(var + ε)`,
//!    `(high − low)/2`) are carried as intervals from correctly rounded `sqrt` and division with
//!    directed neighbours ([`round::up`], [`round::down`]).
//! 2. *Ranges* of forms (for relaxations and remainders) are computed upward.
//! 3. *Relaxations* ([`relax`]) are sound for the slope actually used (computed from the slope),
//!    so rounding of a slope only costs tightness.
//! 4. *Library functions* (`sin`, `cos`, `tanh`, `sinc`'s slope) are allowed 4 ulp (glibc
//!    documents 1–2) plus an absolute term, [`round::libm_margin`].
//! 5. *Substitution* into the piece ([`piece::Piece::step`]) rounds `D·G` and adds the error
//!    bound to the piece's box `rb`; order reduction adds the boxed generators' magnitudes,
//!    rounded up.
//! 6. *Guards*: the zonogon's vertices are padded by a bound on their rounding, then the
//!    existing region tests decide (`crate::geometry::relation`, in `f64` with their own
//!    documented behaviour).
//!
//! The simulated `f64` implementation differs from the real closed loop by rounding of order
//! `10⁻¹⁵` per step (its `sin`/`cos` are [`crate::math::sin_cos`], within 1 ulp for
//! `|θ| ≤ 2²⁰`, measured 0.79 ulp: the figure glibc documents for its own, which the simulator
//! called before; the engine here still bounds the mathematical functions from libm's values
//! with item 4's margins); the f32 network (torch, or `NetworkPrecision::F32`) by up to about `10⁻⁷`
//! in the actions. Neither is covered by the enclosures; both are far below their margins
//! (the tests check the `f64` implementation point by point).
//!
//! No interval crate is used (`inari` was not evaluated in this session); the documented margins
//! keep the build free of target-feature requirements.

// Loops over the three state coordinates index several arrays at once; indices read best.
#![allow(clippy::needless_range_loop)]

pub mod affine;
pub mod closed_loop;
pub mod error;
pub mod interval;
pub mod lipschitz;
pub mod piece;
pub mod relax;
pub mod round;
pub mod strategy;
pub mod trig;
pub mod tube;

pub use closed_loop::{LoopRanges, ProvableSkill, StageTimes};
pub use error::{ProofError, Unsupported};
pub use lipschitz::{LocalBound, LocalGrid};
pub use piece::{Piece, Symbol};
pub use strategy::{prove_strategy, NamedGuard, NamedLeg};
pub use tube::{
    grid_pieces, prove_chain, prove_leg, LegProof, LegReport, ProofLeg, ProofOptions, ProofReport,
    ProofVerdict, StepReport,
};
