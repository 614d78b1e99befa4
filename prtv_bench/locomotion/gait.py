"""The keyframe gait (default): explicit poses under every limit, straight moves between them.

One support-polygon step k rolls from polygon k to k+1 over their shared edge (a, b); r is
the rear foot of polygon k, f = antipode(r) the front node, t₁ = antipode(a) and
t₂ = antipode(b) the two other top nodes. H_k is the convex hull of the four feet of
polygons k and k+1 ("the support triangles in use"). Per step the gait solves three
keyframes (:mod:`.keyframes`):

- **touchdown** A_k: four contacts (a, b, r and f on its planned foot), free t₁, t₂; x_C in
  polygon k at ``touchdown_margin_ratio``·L̂;
- **lift-off** B_k: the same contacts, x_C in polygon k+1 at ``liftoff_margin_ratio``·L̂;
- **stand** S_{k+1}: three contacts (polygon k+1), free r, t₁, t₂, x_C in polygon k+1 at
  ``liftoff_margin_ratio``·L̂, every shadow in H_k ∩ H_{k+1} (so the next step starts inside
  its own hull too);

and moves through four phases with every node on a straight line between two poses:

1. **moving** S_k → A'_k (A_k with the front node ``hover_height_ratio``·L̂ above its foot);
2. **landing** A'_k → A_k: the front node comes straight down onto its foot;
3. **transfer** A_k → B_k: x_C crosses into polygon k+1 over four contacts;
4. **lift** B_k → S_{k+1}: the rear node leaves the ground and becomes a top node.

Why this enforces the limits rather than recording them: on a straight move every member
length is a convex function of time, so it never exceeds the larger of its end values; x_C
is linear in the nodes, so it stays in the (convex) support polygon with its margin when
both end poses have it; every shadow stays in the convex hull H_k when both ends are in it,
and the planner keeps H_k clear of obstacles (``executable_steps``). The non-convex limits
(angles, manipulability, member distance, shortest member) are checked at every instant of
the move; where one would be missed, a pose half-way is solved under all limits and the move
goes through it (up to ``max_repair_depth`` halvings). Each move is paced so that the
fastest member runs at ``speed_safety``·v_max. A violation left after that means the plan
step itself admits no pose; the result names the step, the keyframe and the constraints
(:attr:`Trajectory.infeasible_steps`).

Templates: a keyframe's solution is kept in the frame of its shared edge (origin at the edge
midpoint, axes along the edge and toward the new foot, lengths in units of L̂) and is the
first guess for the next keyframe of the same kind; most steps of a plan are close enough
in shape that the guess already satisfies every tightened bound and no solve is needed.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import partial
from typing import Any

import numpy as np

from prtv_bench.locomotion.direct_lift import lift_candidates
from prtv_bench.locomotion.guesses import (
    EdgeFrame,
    Templates,
    balanced_guess,
    compact_stand_guess,
    cross2,
    foot_index,
    guess_groups,
    placed,
    shape_key,
)
from prtv_bench.locomotion.keyframes import (
    KeyframeProblem,
    Limits,
    accepted_guess,
    halfplanes,
    intersect_regions,
    segments_in_union,
    solve_keyframe,
    straight_samples,
)
from prtv_bench.locomotion.params import LocomotionParams
from prtv_bench.locomotion.trajectory import (
    LANDING,
    LIFT,
    MOVING,
    PHASES,
    START,
    TRANSFER,
    GaitOutput,
)
from prtv_bench.locomotion.truss import ANTIPODE, MEMBERS, N_NODES
from prtv_bench.plan import SupportPolygon


class KeyframeGait:
    """Builds the instants of the keyframe gait along ``polygons``."""

    def __init__(self, polygons: list[SupportPolygon], params: LocomotionParams,
                 weights: np.ndarray, labels: list):
        self.polys = polygons
        self.p = params
        self.w = weights
        self.labels = labels
        # the last solution of each keyframe kind, and solutions by step shape (kept per
        # plan, not per process, so a plan rolls the same whatever ran before it)
        self.kept = Templates(weights)
        self._repair_budget = _REPAIRS_PER_MOVE
        # keyframes solved again from a fresh guess (_solve); a plan that needs more has
        # steps no pose fits, and more tries only cost time (the paper-rules plans)
        self._fresh_budget = _FRESH_SOLVES_PER_PLAN
        # steps with a keyframe that misses a true limit: their moves are not repaired (no
        # via pose can make the step feasible, and searching for one is most of the cost of
        # rolling a plan of infeasible steps)
        self._bad_steps: set[int] = set()
        #: (p0, p1, samples, true problem, first violation, manipulability, arch: the
        #: lowest clean arch (instants, manipulability) or None, when it was tried) of the
        #: move _clean just checked
        self._checked: tuple | None = None
        self.out = GaitOutput([], [], [], [], [], [], [], 0, 0, 0)
        self._limits: dict[tuple, Limits] = {}  # Limits by (L̂, x_C margin, fraction)
        n = len(polygons)
        self.tri = [halfplanes(np.asarray(pl.feet, dtype=float)) for pl in polygons]
        # the shadow regions: hulls of the triangles in use, grown by the shadow margin
        self.hull = []
        self.pair_hull = []
        for k in range(n - 1):
            normal, offset = halfplanes(np.vstack([polygons[k].feet, polygons[k + 1].feet]))
            self.pair_hull.append((normal, offset))      # the transfer's support polygon
            grow = params.shadow_margin_ratio * max(polygons[k].nominal_length_m,
                                                    polygons[k + 1].nominal_length_m)
            self.hull.append((normal, offset + grow))
        if n == 1:
            normal, offset = self.tri[0]
            self.single = (normal, offset + params.shadow_margin_ratio
                           * polygons[0].nominal_length_m)

    # ----------------------------------------------------------------- helpers
    def _problem(self, base: np.ndarray, free: list[int], support, region, scale: float,
                 l_ref: float, com_margin_ratio: float, fraction: float | None = None,
                 choices: bool = True):
        key = (scale, com_margin_ratio, fraction, choices)
        limits = self._limits.get(key)
        if limits is None:
            limits = self._limits[key] = Limits.from_params(self.p, scale, com_margin_ratio,
                                                            fraction, choices)
        return KeyframeProblem(base, free, self.w, limits, support, region, scale, l_ref)

    def _keyframe(self, name: str, step: int, base: np.ndarray, free: list[int], support,
                  region, scale: float, l_ref: float, com_margin_ratio: float,
                  guesses: list[np.ndarray], weight: float = 0.05,
                  com_scale: float = 1.0) -> np.ndarray:
        """Solve, count and (when it misses a limit) report one keyframe; its pose."""
        sol = self._solve(base, free, support, region, scale, l_ref, com_margin_ratio,
                          guesses, weight, com_scale)
        return self._record(sol, name, step)

    def _solve(self, base: np.ndarray, free: list[int], support, region, scale: float,
               l_ref: float, com_margin_ratio: float, guesses: list[np.ndarray],
               weight: float, com_scale: float = 1.0):
        """The KeyframeSolution of one keyframe, not yet counted or reported.

        ``com_scale``: the x_C margins (the solver's and the true stability limit) are
        ratios of ``com_scale``·``scale``, the L̂ of the polygon x_C must stay in: a
        touchdown or lift-off pose is solved at the larger L̂ of its step, but x_C is in
        one polygon, whose stability limit is a ratio of its own L̂ (a margin of the larger
        L̂ made a growing step carry x_C farther than the limit asks)."""
        margin = self.p.keyframe_margin_fraction
        com = com_margin_ratio * com_scale
        accept = self._problem(base, free, support, region, scale, l_ref, com,
                               ACCEPT_FRACTION * margin)
        poses = []
        for group in guess_groups(guesses):     # built on demand, see guesses.LazyGuesses
            fresh = [placed(base, free, guess) for guess in group]
            sol = accepted_guess(accept, fresh) if fresh else None
            if sol is not None:                 # most keyframes: a template fits as it is
                return sol
            poses += fresh
        prob = self._problem(base, free, support, region, scale, l_ref, com)
        true = self._problem(base, free, support, region, scale, l_ref,
                             self.p.stability_margin_ratio * com_scale, 0.0)
        sol = solve_keyframe(prob, poses, true, accept, weight=weight, guesses_checked=True)
        if sol.feasible or len(poses) < 2 or self._fresh_budget <= 0:
            return sol
        self._fresh_budget -= 1
        # no admissible pose from the carried-over guesses (solve_keyframe starts from the
        # first two): once more from the last, least informed guess (the fresh one, where
        # the caller has it), without the gait's shortest keyframe member (a preference,
        # not a limit). PRT-V on workspace 1, condition 9, seed 2 of Table I: touchdowns of
        # ×1.147 growth steps at 0.4-1.2 m, whose carried-over poses led SLSQP nowhere.
        plain = self._problem(base, free, support, region, scale, l_ref, com, choices=False)
        plain_accept = self._problem(base, free, support, region, scale, l_ref, com,
                                     ACCEPT_FRACTION * margin, choices=False)
        again = solve_keyframe(plain, [poses[-1], sol.pose], true, plain_accept,
                               weight=weight)
        return again if len(again.violated) < len(sol.violated) or again.feasible else sol

    def _record(self, sol, name: str, step: int) -> np.ndarray:
        """Count ``sol`` and report it when it misses a limit; its pose."""
        if sol.solved:
            self.out.keyframes_solved += 1
        else:
            self.out.keyframes_reused += 1
        self._report(step, name, sol.violated)
        return sol.pose

    def _report(self, step: int, name: str, missed: list[str]) -> None:
        """Record that keyframe or move ``name`` of ``step`` misses the limits ``missed``:
        only the shadow guarantee (every limit holds; the exact obstacle check decides) is
        an unguarded step, anything else makes the step infeasible."""
        if missed == ["shadow"]:
            self.out.unguarded_steps.append({"step": step, "keyframe": name})
        elif missed:
            self._bad_steps.add(step)
            self.out.infeasible_steps.append({"step": step, "keyframe": name,
                                              "constraints": missed})

    def _emit(self, p0: np.ndarray, p1: np.ndarray, phase: int, step: int,
              ground: list[int], support_len: float, target_len: float, problem_args,
              depth: int = 0, last_ground: list[int] | None = None) -> None:
        """Append the instants of the straight move p0 → p1 (p0 excluded), repairing
        moves that would miss a non-convex limit by going through a solved mid pose."""
        p = self.p
        checked = self._checked
        self._checked = None
        arch = _UNTRIED
        if checked is not None and checked[0] is p0 and checked[1] is p1:
            _, _, poses, true, at, manip, arch = checked    # _clean checked this very move
        else:
            poses = self._samples(p0, p1, support_len)
            true = self._problem(p0, problem_args["free"], problem_args["support"],
                                 problem_args["region"], support_len, target_len,
                                 p.stability_margin_ratio, 0.0)
            at, manip = true.check(poses, _TOL)
        if depth == 0:
            self._repair_budget = _REPAIRS_PER_MOVE
        if at < 0:              # every instant keeps every limit (most moves)
            self._append(poses, phase, step, ground, support_len, target_len, last_ground,
                         manip)
            return
        # an arch _clean found is taken as it is (an instant before the last missed a limit)
        known = arch is not _UNTRIED and arch is not None and step not in self._bad_steps
        if not known:
            g = true.values(poses)
            worst = g.min(axis=1)
            bad = worst < -_TOL
        if known or (bad[:-1].any() and step not in self._bad_steps):
            if arch is _UNTRIED:
                arch = self._arch(poses, p0, p1, problem_args["free"], support_len, true)
            if arch is not None:
                self.out.arches += 1
                self._append(arch[0], phase, step, ground, support_len, target_len,
                             last_ground, arch[1])
                return
        if (bad[:-1].any() and depth < p.max_repair_depth and self._repair_budget > 0
                and step not in self._bad_steps):
            self._repair_budget -= 1
            # split at the worst instant (not always half-way: a dip next to an end pose
            # that sits close to a limit is only cured by a via pose next to it)
            at = int(np.argmin(worst[:-1]))
            mid_guess = poses[at]
            free = problem_args["free"]
            # second guess: the same instant with the free nodes raised (what an arch
            # would do there), for a dip the worst pose itself is too far into
            raised = mid_guess[free].copy()
            raised[:, 2] += ARCH_HEIGHTS[1] * support_len
            self.out.repairs += 1
            mid = self._keyframe(f"{PHASES[phase]} mid pose", step, mid_guess,
                                 free, problem_args["support"],
                                 problem_args["region"], problem_args["scale"], target_len,
                                 problem_args["com_margin"],
                                 [mid_guess[free], raised], weight=2.0)
            self._emit(p0, mid, phase, step, ground, support_len, target_len, problem_args,
                       depth + 1)
            self._emit(mid, p1, phase, step, ground, support_len, target_len, problem_args,
                       depth + 1, last_ground)
            return
        if bad.any() and step not in self._bad_steps:
            # no arch and no via pose within the budget mended this move: the step is
            # reported with what the move breaks (the exact checks count the instants)
            self._report(step, f"{PHASES[phase]} move",
                         true.violated(g[int(np.argmin(worst))]))
        self._append(poses, phase, step, ground, support_len, target_len, last_ground)

    def _arch(self, poses: np.ndarray, p0: np.ndarray, p1: np.ndarray, free: list[int],
              support_len: float, true) -> tuple[np.ndarray, np.ndarray | None] | None:
        """The move p0 → p1 with its free nodes raised on the way by h·sin(πλ), for the
        lowest h of ``ARCH_HEIGHTS`` (× L̂) that keeps every limit at every instant; None
        when none does. A straight move of a node past a fixed one dips the member between
        them (the distance along a line is convex): at small sizes the minimum member length
        is half of L̂ and a top node 0.45·L̂ high over a foot breaks it; raising the node
        mends that without a solved via pose."""
        lam = np.linspace(0.0, 1.0, len(poses) + 1)[1:]
        bump = np.zeros((len(poses), N_NODES, 3))
        bump[:, free, 2] = np.sin(np.pi * lam)[:, None]
        last = len(poses) - 1
        for h in ARCH_HEIGHTS:
            arched = poses + h * support_len * bump
            at, manip = true.check(arched, _TOL)
            if at in (-1, last):            # the end pose may miss
                return arched, manip
        return None

    def _samples(self, p0: np.ndarray, p1: np.ndarray, support_len: float) -> np.ndarray:
        """Instants of the straight move p0 → p1 (p0 excluded): no node moves and no
        member changes by more than ``time_step_ratio``·L̂ between two of them."""
        return straight_samples(p0, p1, self.p.time_step_ratio * support_len,
                                 self.p.max_phase_steps)

    def _append(self, poses: np.ndarray, phase: int, step: int, ground: list[int],
                support_len: float, target_len: float,
                last_ground: list[int] | None = None,
                manip: np.ndarray | None = None) -> None:
        """Record the instants ``poses`` as one block (and, when the check that passed them
        computed it, their manipulability; else NaN)."""
        count = len(poses)
        if not count:
            return
        out = self.out
        out.poses.append(poses)
        out.manip.append(np.full(count, math.nan) if manip is None else manip)
        out.ground.append(_node_bits(ground))
        out.ground_last.append(-1 if last_ground is None else _node_bits(last_ground))
        out.counts.append(count)
        out.phase.append(phase)
        out.step.append(step)
        out.support.append(support_len)
        out.target.append(target_len)

    # ----------------------------------------------------------------- the walk
    def run(self, nodes0: np.ndarray) -> GaitOutput:
        """Touchdown and lift-off poses of every step first (they depend only on the
        feet), then the stand poses, each anchored half-way between the lift-off before
        it and the hover pose after it, so the lift and the next moving phase are short."""
        polys, p = self.polys, self.p
        feet0 = np.asarray(polys[0].feet, dtype=float)
        l0 = polys[0].nominal_length_m
        base = np.zeros((N_NODES, 3))
        base[nodes0, :2] = feet0
        contacts = []
        ground_pose = base
        for k, lab in enumerate(self.labels):
            step = self._contact_keyframes(k, lab, ground_pose)
            contacts.append(step)
            ground_pose = step.lift
        ground = [int(n) for n in nodes0]
        free = [int(ANTIPODE[n]) for n in ground]
        compact = compact_stand_guess(feet0, ground, scale=l0)
        guesses = [np.array([compact[f] for f in free])]
        if contacts:
            guesses.insert(0, 0.5 * (guesses[0] + contacts[0].hover[free]))
        region = self.hull[0] if len(polys) > 1 else self.single
        pose = self._keyframe("initial stand", 0, base, free, self.tri[0], region, l0, l0,
                              p.liftoff_margin_ratio, guesses, weight=0.5)
        self._record_start(pose, ground, l0)
        hovering = False
        for k, step in enumerate(contacts):
            nxt = contacts[k + 1] if k + 1 < len(contacts) else None
            pose, hovering = self._roll_step(k, step, pose, nxt, hovering)
        return self.out

    def _record_start(self, pose: np.ndarray, ground: list[int], length: float) -> None:
        self.out.poses.append(pose[None])
        self.out.manip.append(np.full(1, math.nan))
        self.out.counts.append(1)
        self.out.phase.append(START)
        self.out.step.append(0)
        self.out.ground.append(_node_bits(ground))
        self.out.ground_last.append(-1)
        self.out.support.append(length)
        self.out.target.append(length)

    def _contact_keyframes(self, k: int, lab, ground_pose: np.ndarray) -> _Contacts:
        """Touchdown A_k (and its hover pose A'_k) and lift-off B_k of step k."""
        p = self.p
        old, new = self.polys[k], self.polys[k + 1]
        l_old, l_new = old.nominal_length_m, new.nominal_length_m
        l_span = max(l_old, l_new)
        l_ref = math.sqrt(l_old * l_new)
        a, b, r, f = lab.a, lab.b, lab.rear, lab.front
        pa, pb = ground_pose[a, :2].copy(), ground_pose[b, :2].copy()
        if cross2(pb - pa, lab.new_foot - pa) < 0:  # a right-handed edge frame: mirrored
            a, b, pa, pb = b, a, pb, pa             # steps share their templates
        t1, t2 = int(ANTIPODE[a]), int(ANTIPODE[b])
        frame = EdgeFrame.of_edge(pa, pb, lab.new_foot, l_span)
        hull = self.hull[k]
        base = ground_pose.copy()
        base[f] = np.array([lab.new_foot[0], lab.new_foot[1], 0.0])
        base[[t1, t2]] = 0.0
        spread = 0.25 * (pb - pa)
        inward = np.asarray(old.feet, dtype=float).mean(axis=0) - 0.5 * (pa + pb)
        inward /= max(float(np.linalg.norm(inward)), 1e-300)
        target = 0.5 * (pa + pb) + inward * (p.touchdown_margin_ratio + 0.04) * l_old
        shape = shape_key(frame, base[[r, f], :2], pa, l_old, l_new)
        guesses = self.kept.guesses("touchdown", shape, frame, base, [t1, t2], partial(
            balanced_guess, base, (t1, t2), self.w, target, spread, 0.45 * l_old))
        touch = self._keyframe("touchdown", k, base, [t1, t2], self.tri[k], hull, l_span,
                               l_ref, p.touchdown_margin_ratio, guesses,
                               com_scale=l_old / l_span)
        self.kept.keep("touchdown", frame, touch, [t1, t2], shape)
        hover = self._hover(k, touch, f, [t1, t2], hull, l_span, l_ref, l_old)
        target = 0.5 * (pa + pb) - inward * (p.liftoff_margin_ratio + 0.04) * l_new
        guesses = self.kept.guesses("liftoff", shape, frame, touch, [t1, t2], partial(
            balanced_guess, touch, (t1, t2), self.w, target, spread, 0.45 * l_new))
        lift = self._keyframe("lift-off", k, touch, [t1, t2], self.tri[k + 1], hull, l_span,
                              l_ref, p.liftoff_margin_ratio, guesses,
                              com_scale=l_new / l_span)
        self.kept.keep("liftoff", frame, lift, [t1, t2], shape)
        return _Contacts(a, b, r, f, t1, t2, touch, hover, lift, l_old, l_new, l_span)

    def _hover(self, k: int, touch: np.ndarray, f: int, top: list[int], hull, l_span: float,
               l_ref: float, l_old: float) -> np.ndarray:
        """The hover pose A'_k: the touchdown pose with the front node raised
        ``hover_height_ratio``·L̂ above its foot, when that pose keeps every limit; else the
        same raise with the two top nodes solved as a keyframe. Raising the front node
        alone can close a node angle at a top node (PRT-V on workspace 1, condition 12
        seed 3, step 116: 25° limit, 24.99° at the hover pose), and a landing that starts
        outside a limit cannot be mended by via poses."""
        p = self.p
        hover = touch.copy()
        hover[f, 2] = p.hover_height_ratio * l_old
        true = self._problem(hover, top, self.tri[k], hull, l_span, l_ref,
                             p.stability_margin_ratio * l_old / l_span, 0.0)
        if true.values(hover[None])[0].min() >= -_TOL:
            return hover
        return self._keyframe("hover", k, hover, top, self.tri[k], hull, l_span, l_ref,
                              p.touchdown_margin_ratio, [touch[top]], weight=2.0,
                              com_scale=l_old / l_span)

    def _roll_step(self, k: int, c: _Contacts, pose: np.ndarray, nxt: _Contacts | None,
                   hovering: bool = False):
        """The moves of step k from ``pose`` (S_k, or A'_k when ``hovering``); returns the
        pose it ends in and whether that is already the next step's hover pose.

        After the transfer the truss goes straight from the lift-off pose to the next
        step's hover pose when every instant of that move keeps every limit and every node
        and member shadow inside the two hulls in use (H_k ∪ H_{k+1}): the rear node lifts
        on the way. Otherwise it goes through a solved stand pose S_{k+1}.
        """
        p = self.p
        new = self.polys[k + 1]
        hull = self.hull[k]
        a, b, r, f, t1, t2 = c.a, c.b, c.r, c.f, c.t1, c.t2
        new_ground = [a, b, f]
        free_s = [r, t1, t2]
        three = [a, b, r]
        four = [a, b, r, f]
        args_k = {"free": [f, t1, t2], "support": self.tri[k], "region": hull,
                  "scale": c.l_old, "com_margin": p.touchdown_margin_ratio}
        if not hovering:
            self._emit(pose, c.hover, MOVING, k, three, c.l_old, c.l_old, args_k)
        self._emit(c.hover, c.touch, LANDING, k, three, c.l_old, c.l_span, args_k,
                   last_ground=four)
        args_t = {"free": [t1, t2], "support": self.pair_hull[k],
                  "region": hull, "scale": c.l_span, "com_margin": p.stability_margin_ratio}
        if not self._clean(c.touch, c.lift, args_t, c.l_new, c.l_span):
            c = self._closer_liftoff(k, c, args_t)
        self._emit(c.touch, c.lift, TRANSFER, k, four, c.l_new, c.l_span, args_t)
        if nxt is not None:
            # the rear node first rises straight up off its foot by h·L̂ (the mirror of a
            # landing; h = 0: no vertical rise), then everything moves straight to the next
            # hover pose; of the heights tried, the fastest whose move keeps every limit
            direct = self._direct_lift(k, c, nxt, free_s)
            if direct is not None:
                up, across, manip = direct
                half = len(across) // 2
                u = len(up)
                if manip is None:
                    manip = np.full(u + len(across), np.nan)
                self._append(up, LIFT, k, new_ground, c.l_new, c.l_new, None, manip[:u])
                self._append(across[:half], LIFT, k, new_ground, c.l_new, c.l_new, None,
                             manip[u:u + half])
                self._append(across[half:], MOVING, k + 1, new_ground, c.l_new, c.l_new,
                             None, manip[u + half:])
                self.out.direct += 1
                return nxt.hover, True
        region_next = hull if nxt is None else intersect_regions(hull, self.hull[k + 1])
        new_feet = np.asarray(new.feet, dtype=float)
        order = [foot_index(new_feet, c.lift[n, :2]) for n in new_ground]
        compact = compact_stand_guess(new_feet[order], new_ground, scale=c.l_new)
        guesses = [np.array([compact[n] for n in free_s])]
        if nxt is not None:  # half-way between this lift-off and the next hover pose
            guesses.insert(0, 0.5 * (c.lift[free_s] + nxt.hover[free_s]))
        stand = self._keyframe("stand", k, c.lift, free_s, self.tri[k + 1], region_next,
                               c.l_new, c.l_new, p.liftoff_margin_ratio, guesses, weight=0.5)
        args_l = {"free": free_s, "support": self.tri[k + 1], "region": hull,
                  "scale": c.l_new, "com_margin": p.liftoff_margin_ratio}
        self._emit(c.lift, stand, LIFT, k, new_ground, c.l_new, c.l_new, args_l)
        return stand, False

    def _direct_lift(self, k: int, c: _Contacts, nxt: _Contacts,
                     free_s: list[int]) -> tuple[np.ndarray, np.ndarray, Any] | None:
        """The instants (rise, move across; and their manipulability) of the direct lift
        B_k → A'_{k+1} for the fastest rise height of ``DIRECT_LIFT_HEIGHTS`` and
        ``lift_height_ratio`` (× L̂; 0: straight from the lift-off pose) whose move keeps
        every limit and every shadow in the hulls in use (_direct_ok); None when none does.
        The candidates are checked in the order of their time (Σ over instants of the
        largest member change, what roll_keyframes paces), so the first clean one is the
        fastest."""
        heights = sorted(set(DIRECT_LIFT_HEIGHTS) | {float(self.p.lift_height_ratio)})
        res = self.p.time_step_ratio * c.l_new
        steps = self.p.max_phase_steps
        for _, h, raised in lift_candidates(c.lift, nxt.hover, c.r, c.l_new, heights, res,
                                            steps):
            up = (straight_samples(c.lift, raised, res, steps) if h > 0
                  else np.zeros((0, N_NODES, 3)))
            across = straight_samples(raised, nxt.hover, res, steps)
            ok, manip = self._direct_ok(np.concatenate([up, across]), free_s, k, c.l_new)
            if ok:
                return up, across, manip
        return None

    def _clean(self, p0: np.ndarray, p1: np.ndarray, args, support_len: float,
               target_len: float) -> bool:
        """Whether the move p0 → p1 keeps every limit at every instant, straight or on an
        arch (see _arch)."""
        poses = self._samples(p0, p1, support_len)
        true = self._problem(p0, args["free"], args["support"], args["region"], support_len,
                             target_len, self.p.stability_margin_ratio, 0.0)
        at, manip = true.check(poses, _TOL)
        arch = (_UNTRIED if at in (-1, len(poses) - 1)     # the end pose may miss (_emit)
                else self._arch(poses, p0, p1, args["free"], support_len, true))
        # kept for _emit, which is called next with the same move (not checked twice)
        self._checked = (p0, p1, poses, true, at, manip, arch)
        return arch is _UNTRIED or arch is not None

    def _closer_liftoff(self, k: int, c: _Contacts, args_t) -> _Contacts:
        """A lift-off pose solved from the touchdown pose itself, taken when the transfer
        to it is clean and the transfer to the first one is not: a lift-off placed from an
        earlier step's template can sit on the far side of the top nodes (the transfer
        then sweeps members through each other, which no via pose mends). The rear and
        the top nodes of the lift-off pose do not enter the next step's keyframes (only
        the feet do), so replacing it here changes nothing else."""
        old, new = self.polys[k], self.polys[k + 1]
        free = [c.t1, c.t2]
        sol = self._solve(c.touch, free, self.tri[k + 1], self.hull[k], c.l_span,
                          math.sqrt(old.nominal_length_m * new.nominal_length_m),
                          self.p.liftoff_margin_ratio, [c.touch[free]], weight=2.0,
                          com_scale=c.l_new / c.l_span)
        if sol.feasible and self._clean(c.touch, sol.pose, args_t, c.l_new, c.l_span):
            self.out.keyframes_solved += 1
            self.out.liftoffs_replaced += 1
            return dataclasses.replace(c, lift=sol.pose)
        return c

    def _direct_ok(self, poses: np.ndarray, free: list[int], k: int,
                   length: float) -> tuple[bool, np.ndarray | None]:
        """Whether every instant of a lift-to-hover move keeps every limit, x_C in polygon
        k+1 and every node and member shadow in H_k ∪ H_{k+1}; and the instants'
        manipulability from that check (None from the numpy code)."""
        nothing = (np.zeros((0, 2)), np.zeros(0))
        true = self._problem(poses[0], free, self.tri[k + 1], nothing, length, length,
                             self.p.stability_margin_ratio, 0.0)
        at, manip = true.check(poses, _TOL)
        if at >= 0:
            return False, None
        starts = poses[:, MEMBERS[:, 0], :2].reshape(-1, 2)
        ends = poses[:, MEMBERS[:, 1], :2].reshape(-1, 2)
        return segments_in_union(starts, ends, self.hull[k], self.hull[k + 1]), manip


def _node_bits(nodes: list[int]) -> int:
    """The nodes as a bit mask (bit n: node n), how GaitOutput records contacts."""
    bits = 0
    for node in nodes:
        bits |= 1 << int(node)
    return bits


@dataclass
class _Contacts:
    """The contact keyframes of one step and its node roles (a, b in a right-handed
    edge frame)."""

    a: int
    b: int
    r: int
    f: int
    t1: int
    t2: int
    touch: np.ndarray
    hover: np.ndarray
    lift: np.ndarray
    l_old: float
    l_new: float
    l_span: float


#: rise heights (× L̂) of the rear node tried for a direct lift, besides lift_height_ratio
#: (0: the truss moves straight from the lift-off pose to the next hover pose); the fastest
#: one that keeps every limit is taken (_direct_lift)
DIRECT_LIFT_HEIGHTS = (0.0, 0.1, 0.2, 0.3)
#: heights (× L̂) of the arches tried on a move that dips below a limit (see _arch)
ARCH_HEIGHTS = (0.05, 0.15, 0.3)
#: a guess is taken without solving when it meets the limits tightened by this fraction of
#: the solver's margin
ACCEPT_FRACTION = 0.5
#: at most this many via poses per move (a move that needs more is a plan step the gait
#: cannot roll; more tries only cost time)
_REPAIRS_PER_MOVE = 12
#: at most this many keyframes per plan are solved again from a fresh guess (_solve)
_FRESH_SOLVES_PER_PLAN = 4
#: slack tolerance (units of L̂): a node exactly on a hull vertex is inside
_TOL = 1e-7
#: a move's arch not tried yet (see _clean)
_UNTRIED = object()
