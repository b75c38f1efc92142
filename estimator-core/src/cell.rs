//! The LSTM cell update of one step, from the gate pre-activations to the new states.
//!
//! For each unit: `i, f, o = sigmoid(g_i, g_f, g_o)`, `c = f * c + i * tanh(g_c)`,
//! `h = o * tanh(c)` (burn's gate order: input, forget, output, cell). On x86_64 four units go
//! through SSE at a time with the activations' four-lane forms, whose lanes have the scalar
//! bits, and the same multiplies and adds; on the Cortex-M FPU targets the fast activations'
//! cell runs in one assembly kernel (`activation/mprofile.rs`); the remaining units (and other
//! targets) run the portable loop.

use crate::activation::ActivationFns;

/// Updates `c` and writes `h_new` from `gates` (`4h` values: the input, forget, output and
/// cell gates' pre-activations, `h` each), `h = c.len()`.
#[inline(always)]
pub(crate) fn update<A: ActivationFns>(gates: &[f32], c: &mut [f32], h_new: &mut [f32]) {
    let h = c.len();
    let (gi, rest) = gates.split_at(h.min(gates.len()));
    let (gf, rest) = rest.split_at(h.min(rest.len()));
    let (go, gc) = rest.split_at(h.min(rest.len()));
    #[cfg(target_arch = "x86_64")]
    let ([gi, gf, go, gc], c, h_new) = sse_units::<A>([gi, gf, go, gc], c, h_new);
    #[cfg(mprofile_fpu)]
    let ([gi, gf, go, gc], c, h_new) = {
        let done = A::cell_units([gi, gf, go, gc], c, h_new);
        (
            [gi, gf, go, gc].map(|g| g.get(done..).unwrap_or(&[])),
            c.get_mut(done..).unwrap_or(&mut []),
            h_new.get_mut(done..).unwrap_or(&mut []),
        )
    };
    let cells = c.iter_mut().zip(h_new.iter_mut());
    for ((((i, f), o), g), (c, hn)) in gi.iter().zip(gf).zip(go).zip(gc).zip(cells) {
        let (i, f, o, g) = (A::sigmoid(*i), A::sigmoid(*f), A::sigmoid(*o), A::tanh(*g));
        *c = f * *c + i * g;
        *hn = o * A::tanh(*c);
    }
}

/// The states of one step's units.
#[cfg(target_arch = "x86_64")]
type Units<'g, 'c> = ([&'g [f32]; 4], &'c mut [f32], &'c mut [f32]);

/// The first `4 * (n / 4)` units in SSE, `n` the shortest of the six runs; returns the rest
/// for the portable loop.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn sse_units<'g, 'c, A: ActivationFns>(
    gates: [&'g [f32]; 4],
    c: &'c mut [f32],
    h_new: &'c mut [f32],
) -> Units<'g, 'c> {
    use core::arch::x86_64::{_mm_add_ps, _mm_loadu_ps, _mm_mul_ps, _mm_storeu_ps};
    let [gi, gf, go, gc] = gates;
    let n = [gi.len(), gf.len(), go.len(), gc.len(), c.len(), h_new.len()]
        .into_iter()
        .min()
        .unwrap_or(0);
    let quads = n / 4;
    for q in 0..quads {
        let at = 4 * q;
        // SAFETY: `at + 4 <= n`, within every slice; `loadu`/`storeu` need no alignment.
        unsafe {
            let load = |s: &[f32]| _mm_loadu_ps(s.as_ptr().add(at));
            let (i, f) = (A::sigmoid4(load(gi)), A::sigmoid4(load(gf)));
            let (o, g) = (A::sigmoid4(load(go)), A::tanh4(load(gc)));
            let cp = c.as_mut_ptr().add(at);
            let cn = _mm_add_ps(_mm_mul_ps(f, _mm_loadu_ps(cp)), _mm_mul_ps(i, g));
            _mm_storeu_ps(cp, cn);
            _mm_storeu_ps(h_new.as_mut_ptr().add(at), _mm_mul_ps(o, A::tanh4(cn)));
        }
    }
    let done = 4 * quads;
    (
        gates.map(|g| g.get(done..).unwrap_or(&[])),
        c.get_mut(done..).unwrap_or(&mut []),
        h_new.get_mut(done..).unwrap_or(&mut []),
    )
}
