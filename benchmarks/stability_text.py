"""The text of docs/stability.md; benchmarks/stability.py fills in the numbers and tables.

Every number in braces comes from the run; the prose around them states what the
tables show and why (it was written against the run it documents and names it)."""

TEXT = """# Stability: where each method fails, and why

- machine: {cpu}, {cores} cores; date: {date}; thermocontact git {git}
- regenerate: `{cmd}` (about {elapsed_min:.1f} min; `--quick` for a smoke run); data:
  `benchmarks/results/stability.json`
- {n_runs} runs in the grid: Example 1 and Example 2 (the scenes, refined uniformly by r) and the
  Barber block (`tests/test_thermal_existence.py`'s heated block, 10 × 5 mm, nx = 4r by 2 Q8) at
  r = 1, 2; μ ∈ {{0, 0.1, 0.3, 0.5, 1, 2}}; increments ∈ {{1, 2, 5, 10, 50}}; for the penalty method
  also the factor 1e0 … 1e16, always with `penetration_tol` = 1 % of the peak displacement
  ({tols}).

The methods are described in [methods.md](methods.md); their accuracy and cost where they work in
[benchmarks.md](benchmarks.md).

## Outcomes

{counts_table}

(ok = converged; ray = `LcpRayTermination`, piv = `PivotLimit`, cyc = `CyclingError`, osc =
`StatusOscillation`, newt = `NewtonDivergence`, pen = `PenetrationError`, noeq = `NoEquilibrium`,
ver = `VerificationError`.) Every failure is a typed exception naming the increment; no run
returned a state that violates the contact conditions. Converged runs of `lemke` and `staggered`
have complementarity residuals ≤ 1e-9; the penalty's are reported with its penetration.

In short:

* **lemke** fails where friction is large (μ = 2 on Example 1 at every increment count) — M is
  no longer copositive (§1) — and on the Barber block for μ ≤ 1.5, where no steady state
  exists (§5). On Example 2 it now converges in as many runs as the staggered method (earlier
  solver versions also failed at μ = 2 with 5 and 50 increments; the warm-start predictor
  changed the path there, §1).
* **staggered** fails at the same large μ on Example 1 (its mechanical LCP is Lemke's without
  the thermal rows) but is the most robust of the three on Example 2, and it oscillates on the
  Barber block (§5).
* **penalty** fails where the Newton (active-set) iteration does not settle — at large μ and
  in large increments ({newton_e2_friction} of its {penalty_e2_friction} frictional Example 2
  runs end in `NewtonDivergence`) — beyond a factor of {factor_min_bad} (round-off), below ~1e2 by
  penetration above the tolerance ({pen_errors} runs), and on the Barber block where no steady
  state exists (§4, §5).

## The maps

Outcome per cell, mesh level r = 1 (left) and r = 2 (right); cell text: ok and the iteration
count when above 1, or the failure and the increment it happened at.

![Lemke: outcome over mu and increments]({img_lemke})

![Staggered: outcome over mu and increments]({img_staggered})

![Penalty: outcome over mu and increments, and over mu and the penalty factor]({img_penalty})

## 1. Copositivity of M as μ grows (Lemke; the staggered method's mechanical LCP)

Lemke's method is guaranteed to process an LCP whose M is copositive-plus (xᵀMx ≥ 0 for
x ≥ 0, and xᵀMx = 0 with x ≥ 0, Mx ≥ 0 implying (M + Mᵀ)x = 0): then a secondary ray proves that
no solution exists. Without friction the mechanical block of M is the symmetric positive
(semi)definite compliance, so the guarantee holds. Friction breaks the symmetry: with
S = T⁺ − μP, one pair with compliances W_nn, W_tt and no coupling W_nt gives, for
w = (P, T⁺, D_T⁻),

    M = [[ W_nn, 0, 0 ], [ −μ W_tt, W_tt, 1 ], [ 2μ, −1, 0 ]],
    xᵀMx = W_nn P² − μ W_tt P T⁺ + W_tt T⁺² + 2μ P D_T⁻,

which is copositive only while μ W_tt ≤ 2 √(W_nn W_tt), i.e. **μ ≤ 2 √(W_nn / W_tt)**; with the
coupling W_nt and many pairs the bound is lower. For Example 1 the penalty's own stiffnesses
(k = factor / mean compliance) give mean W_nn / mean W_tt = k_t / k_n ≈ {kratio}, so the one-pair
bound is μ ≈ {bound}; the coupled pairs fail earlier, as the scan shows. The thermal
rows (Θ = T Q + c_θ with T negative definite) are not copositive at any μ; the paired solver
handles them by pairing and restarts (formulation.md §5), so for the paired LCP the failure
surfaces either as a ray or as a restart that revisits a basis (`CyclingError`).

A solution exists where Lemke fails: in one increment Example 1 sticks at every pair for μ ≥ 1,
and a state admissible at μ = 1 (|S| ≤ μP) is admissible at every larger μ. The penalty method
finds that all-stick state at every μ > 1 of the scan below (at μ = 1 itself its active set
oscillates, §4); Lemke stops at μ = {scan_lemke_r1}
(r = 1) / {scan_lemke_r2} (r = 2), the staggered method's mechanical LCP at {scan_staggered_r1} /
{scan_staggered_r2}. Example 1, one increment, μ from 1 to 2.5 (status string: 0 open, 1 stick,
2 slip, from x = 0 to x = 10):

{mu_scan_table}

So `LcpRayTermination` and `CyclingError` at large μ say "Lemke did not find the solution", not
"there is none" — and the `CyclingError` message's attribution to Barber's paradox is wrong for
these cases (the all-stick state is consistent with its own temperature field). On Example 2
(r = 1) the gap closes on the way and the outcome at μ ≥ 1 depends on the increment that closes
it; the staggered method, which never has the thermal rows in its LCP, solves more of these
cells:

Lemke, Example 2, r = 1:

{lemke_e2_table}

Staggered, Example 2, r = 1:

{staggered_e2_table}

Up to commit 4e6354b (before the block-triangular solver of `lcp/`) Lemke failed two of these cells at μ = 2 (a
`VerificationError` at 5 increments — a candidate with three slipping pairs whose friction force
pointed along their slip, correctly rejected — and a `CyclingError` at 50). The warm start now
exchanges in one block the slacks that the new load made negative (the pairs an increment
closes, `lcp::State::predict`), which starts Lemke's path elsewhere: both cells converge, with
Coulomb's law checked at every pair (`tests/test_methods.py::
test_lemke_at_large_mu_on_example2_obeys_coulomb_or_is_rejected`). Past copositivity nothing
guarantees either path; what stays guaranteed is that a candidate is verified before it is
returned (`tests/test_methods.py::test_verification_rejects_what_misses_the_tolerance`).

## 2. Degeneracy at zero initial gaps (Example 1) and the lexicographic rule

Example 1 starts with every gap zero, and every frictional LCP has zero constants in its T⁻ rows
(T⁻ = 2μP − T⁺): ties in the ratio test are the rule, not the exception, and a plain
minimum-ratio rule can cycle on them. The lexicographic rule breaks the ties as an infinitesimal
perturbation of r would, so the zero-gap problem takes the same pivots as the same problem with
its gaps perturbed by ±1e-12 mm, and warm starts then need no pivot at all (proportional loading):

{degeneracy_table}

No run of the grid on Example 1 failed for μ ≤ 1, at any increment count, in either method
that pivots.

## 3. Penalty conditioning (cond ~ factor)

k_n, k_t, h_c = factor / mean compliance, so the penalty rows of the Newton matrix are O(factor)
against the O(1) identity: cond ~ factor. The penetration, and with it the force error, fall
as 1/factor; the dense LU of the small condensed system is backward stable, so the conditioning
costs nothing visible until the penetration itself (≈ 3e-3 mm / factor here) falls to the
round-off the computed gap carries (|δ| ≈ 1e-2 mm times the unit round-off 1e-16, amplified by the
conditioning): from then on the sign test that decides the active set is
decided by round-off and the iteration oscillates or runs into its limit. Every case below converged
up to a factor of {factor_max_ok}; the first failures at the top come at {factor_min_bad}. At the low end the
penetration exceeds 1 % of the peak displacement below a factor of ~1e2 (`PenetrationError`).

![Penalty: error against the factor]({img_factor})

10 increments, r = 1, error of the final total normal force against Lemke / largest penetration
(mm) / Newton iterations:

{factor_table}

## 4. The penalty's active set: Newton divergence

The semi-smooth Newton iteration takes full steps with no damping. For the regularised Coulomb
law the update of a slipping pair uses the elastic trial S* = S_prev − k_t Δδ_t. When the slip of
a pair that should stick comes out reversed, |S*| exceeds μP on the other side (for any k_t with
k_t |Δδ_t| > 2μP); switched straight to slip in the opposite direction, the next iterate reverses
it back — a two-cycle. The core therefore returns such a pair to *stick* first (`penalty.rs`);
before that rule the penalty failed on Example 2 in the increment after first contact at every
factor. The iteration also starts, at the first increment, from the pairs closed under the
external load alone, so that a body held only by its contacts (declared free rigid modes: the
Hertz scene, the Barber block) has a solvable first system. What remains of the `NewtonDivergence`s
are active sets that keep changing at large μ and in large increments, and the factors where
round-off decides the active set (§3); a repeated active set is detected and reported, never
returned.

Penalty, Example 1, r = 1, factor 1e4 (res = residual of the last Newton system, pen =
penetration in mm):

{penalty_e1_table}

Penalty, Example 2, r = 1, factor 1e4:

{penalty_e2_table}

## 5. Barber's paradox: no steady state

With the conventional thermal contact condition — a closed pair conducts perfectly, an open one
is insulated — heat flowing out of an elastic body into a rigid conductor can admit no steady
state (Barber, "Contact problems involving a cooled punch", J. Elasticity 8, 1978; Comninou and
Dundurs, J. Appl. Mech. 46, 1979). Roughly, on the block: heated on top and cooled through
its contact, it bends with its hot top the longer side, so where the bottom is closed (and held
at 0 °C) it tends to pull away from the floor (the contact would carry tension: not closed);
where it is open the bottom, now insulated, warms up and expands into the floor (it would
penetrate: not open). Neither
status is consistent with the temperature field it produces. The remedy in the literature is a
pressure-dependent thermal contact resistance (Barber, Dundurs and Comninou, J. Appl. Mech. 47,
1980), which this model, like the paper, does not have.

The enumeration of `tests/test_thermal_existence.py` makes this exact: for every closed set C of
the block's bottom pairs, hold the closed nodes at the floor's 0 °C, insulate the open ones,
solve the mechanical contact problem with that temperature field, and call C consistent when
the solution closes exactly C. Extended here to friction:

{barber_table}

No closed set is consistent for μ ≤ 1.5, and every method stops there with its typed error:
Lemke's restarts revisit a basis (`CyclingError`), the staggered passes alternate between closed
sets (`StatusOscillation`), the penalty's active set keeps changing (`NewtonDivergence`). With μ = 2 one state is
consistent — the corner pair alone, slipping at |S| = μP, friction carrying what the bending
would otherwise open — and Lemke and the staggered method find exactly it.

## 6. Path dependence of friction under large increments

Friction is path dependent; the increments discretise the path by backward Euler, the slip of
an increment being δ_t(λ_k) − δ_t(λ_(k−1)). Example 1 is closed from the first increment and its
load is proportional, so the contact state is the same at every load factor once established
and the final state does not depend on the increments (S = {example1_S1:.3f} N/mm with 1
increment, {example1_S50:.3f} with 50). Example 2 closes its gap on the way (at λ ≈ 0.755): the
increment that closes it counts the tangential motion of the whole increment, including the free
thermal expansion before the touch, as frictional slip. The final state then depends on where
that increment starts: at μ = 0.3, S = {example2_S1:.3f} N/mm with 1 increment,
{example2_S50:.3f} with 50 and {example2_S200:.3f} with 200 — the tangential force changes sign —
and the normal force by {example2_dF:.1%} between 1 and 50. At μ = 0.1 and 0.3, where every
pair but the one on the symmetry line slips in the closing increment, the results depend only on the load factor that increment
starts from (5, 10 and 20 increments, all closing at λ = 0.8, agree to the last digit) and
converge as it approaches the touch; at μ = 1 some pairs stick at the touch and the last one is
still open, and the later steps matter too. Lemke and the staggered method agree on
every converged cell (the table notes any difference).

![Path dependence]({img_path})

Final total normal force F and tangential force S, Lemke, r = 1:

{path_table}

## Each failure in the test suite

| failure (this study) | exception | test |
|---|---|---|
| Lemke / mechanical LCP beyond copositivity (Example 1, μ = 2, one increment; the state exists) | `LcpRayTermination` (staggered), `LcpRayTermination` or `CyclingError` (lemke) | `tests/test_methods.py::test_lemke_guarantee_ends_as_mu_grows` |
| a candidate above `verify_tol` (once: Lemke's wrong candidate on Example 2 at μ = 2, 5 increments) | `VerificationError` | `tests/test_methods.py::test_verification_rejects_what_misses_the_tolerance`, `::test_lemke_at_large_mu_on_example2_obeys_coulomb_or_is_rejected` |
| Barber's paradox, paired LCP | `CyclingError` | `tests/test_methods.py::test_barber_block_each_method_fails_with_its_error`, `tests/test_thermal_existence.py` |
| Barber's paradox, staggered passes | `StatusOscillation` | same; `crates/tc-core/tests/methods.rs::each_method_fails_loudly_where_no_steady_state_exists` |
| Barber's block has a state at μ = 2 | — (converges) | `tests/test_methods.py::test_barber_block_has_a_state_with_enough_friction` |
| penalty: body held only by contact (fixed: starts from the pairs closed under the load) | — (converges) | `tests/test_methods.py::test_penalty_starts_a_body_held_only_by_contact` |
| penalty: active set oscillated after first contact (fixed: a reversing slip returns to stick) | — (converges) | `tests/test_methods.py::test_penalty_converges_after_first_contact_with_friction` |
| penalty: factor beyond round-off | `NewtonDivergence` | `tests/test_methods.py::test_penalty_error_falls_as_one_over_factor_until_round_off` |
| penalty: penetration above tolerance | `PenetrationError` | `tests/test_methods.py::test_penalty_penetration_above_tolerance`; `crates/tc-core/tests/methods.rs::soft_penalty_penetration_is_reported_and_bounded` |
| path dependence (1 vs 50 increments) | — | `tests/test_methods.py::test_friction_path_dependence_under_large_increments` |

`PivotLimit` and `NoEquilibrium` did not occur in the grid; they are covered by
`tests/test_core.py`.
"""
