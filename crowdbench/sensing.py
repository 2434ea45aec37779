"""The compiled pass behind every observation: self state, neighbours and walls, nearest first.

:func:`fill_world` writes one world's rows of the twelve observation arrays
(:mod:`crowdbench.observation` says what they hold); :func:`observe_world_kernel` and
:func:`observe_batch_kernel` run it for one world and for a batch of worlds of one layout,
world-major. Every value is rounded to float32 first and every difference is taken in float32,
as RVO2 does; neighbours and segments are the first ``K`` / ``M`` of a stable sort by squared
distance.
"""

from __future__ import annotations

import numba as nb
import numpy as np


@nb.njit(cache=True, inline="always")
def _clip(x, lo, hi):  # pragma: no cover - compiled
    # np.clip's float rule: NaN stays NaN, then max with lo, then min with hi
    if x != x:
        return x
    x = x if x > lo else lo
    return x if x < hi else hi


@nb.njit(cache=True)
def fill_world(
    pos,
    vel,
    goal,
    v_max,
    heading,
    rad,
    observers,
    rng,
    sees_robots,
    is_robot,
    active,
    segs,
    n_seg,
    e,
    e2,
    vb,
    row0,
    pos32,
    dist_sq,
    order,
    seg32,
    seg_dist,
    seg_order,
    o_pos,
    o_vel,
    o_goal,
    o_vmax,
    o_head,
    o_rad,
    o_npos,
    o_nvel,
    o_nrad,
    o_nmask,
    o_seg,
    o_smask,
):  # pragma: no cover - compiled
    """Write rows ``row0 .. row0 + N`` of the (zeroed) outputs for one world's observers.

    Every value is rounded to float32 first, and every difference is taken in float32, as
    the observation's contract (and RVO2) has it. Neighbours and segments are the first
    ``K`` / ``M`` of a stable sort by squared distance (ties by index).
    """
    n_agents = pos.shape[0]
    k_max = o_npos.shape[1]
    m_max = o_seg.shape[1]
    f32 = np.float32
    zero = f32(0.0)
    one = f32(1.0)
    for j in range(n_agents):
        pos32[j, 0] = f32(pos[j, 0])
        pos32[j, 1] = f32(pos[j, 1])
    n_s = n_seg if m_max > 0 else 0  # no rows to fill: skip the walls, as no candidate fits
    for s in range(n_s):
        for c in range(4):
            seg32[s, c] = f32(segs[s, c])
    for r in range(observers.shape[0]):
        i = observers[r]
        if i < 0 or i >= n_agents:
            raise IndexError("observer index out of range")
        row = row0 + r
        px = pos32[i, 0]
        py = pos32[i, 1]
        o_pos[row, 0] = _clip(px, -e, e)
        o_pos[row, 1] = _clip(py, -e, e)
        o_vel[row, 0] = _clip(f32(vel[i, 0]), -vb, vb)
        o_vel[row, 1] = _clip(f32(vel[i, 1]), -vb, vb)
        o_goal[row, 0] = _clip(f32(goal[i, 0]), -e, e)
        o_goal[row, 1] = _clip(f32(goal[i, 1]), -e, e)
        o_vmax[row, 0] = f32(v_max[i])
        o_head[row, 0] = f32(heading[i])
        o_rad[row, 0] = f32(rad[i])

        # neighbours strictly within range, nearest first
        rr = f32(rng[r])
        range_sq = rr * rr
        kept = 0
        for j in range(n_agents if k_max > 0 else 0):
            if j == i or not active[j] or (is_robot[j] and not sees_robots[r]):
                continue
            dx = pos32[j, 0] - px
            dy = pos32[j, 1] - py
            d = dx * dx + dy * dy
            if d < range_sq:
                # keep the K nearest sorted; equal distances stay in index order, so these
                # are the first K rows of a stable sort of every candidate
                if kept == k_max:
                    if d >= dist_sq[k_max - 1]:
                        continue
                    m = k_max - 1  # the farthest kept one drops out
                else:
                    m = kept
                    kept += 1
                while m > 0 and dist_sq[m - 1] > d:
                    dist_sq[m] = dist_sq[m - 1]
                    order[m] = order[m - 1]
                    m -= 1
                dist_sq[m] = d
                order[m] = j
        for m in range(kept):
            j = order[m]
            o_npos[row, m, 0] = _clip(pos32[j, 0] - px, -e2, e2)
            o_npos[row, m, 1] = _clip(pos32[j, 1] - py, -e2, e2)
            o_nvel[row, m, 0] = _clip(f32(vel[j, 0]), -vb, vb)
            o_nvel[row, m, 1] = _clip(f32(vel[j, 1]), -vb, vb)
            o_nrad[row, m] = f32(rad[j])
            o_nmask[row, m] = one

        # segments whose nearest point is strictly within range, nearest first
        kept = 0
        for s in range(n_s):
            ax = seg32[s, 0] - px
            ay = seg32[s, 1] - py
            bx = seg32[s, 2] - px
            by = seg32[s, 3] - py
            ex = bx - ax
            ey = by - ay
            len_sq = ex * ex + ey * ey
            t = zero
            if len_sq > 0:
                t = -(ax * ex + ay * ey) / len_sq
                t = min(max(t, zero), one)
            cx = ax + t * ex
            cy = ay + t * ey
            d = cx * cx + cy * cy
            if d < range_sq:
                if kept == m_max:
                    if d >= seg_dist[m_max - 1]:
                        continue
                    m = m_max - 1
                else:
                    m = kept
                    kept += 1
                while m > 0 and seg_dist[m - 1] > d:
                    seg_dist[m] = seg_dist[m - 1]
                    seg_order[m] = seg_order[m - 1]
                    m -= 1
                seg_dist[m] = d
                seg_order[m] = s
        for m in range(kept):
            s = seg_order[m]
            o_seg[row, m, 0] = _clip(seg32[s, 0] - px, -e2, e2)
            o_seg[row, m, 1] = _clip(seg32[s, 1] - py, -e2, e2)
            o_seg[row, m, 2] = _clip(seg32[s, 2] - px, -e2, e2)
            o_seg[row, m, 3] = _clip(seg32[s, 3] - py, -e2, e2)
            o_smask[row, m] = one


@nb.njit(cache=True)
def observe_world_kernel(
    pos,
    vel,
    goal,
    v_max,
    heading,
    rad,
    observers,
    rng,
    sees_robots,
    is_robot,
    active,
    segs,
    e,
    e2,
    vb,
    *out,
):  # pragma: no cover - compiled
    """One world's observers: ``pos`` ``(A, 2)`` ..., every segment of ``segs`` a wall."""
    n_agents = pos.shape[0]
    n_seg = segs.shape[0]
    fill_world(
        pos,
        vel,
        goal,
        v_max,
        heading,
        rad,
        observers,
        rng,
        sees_robots,
        is_robot,
        active,
        segs,
        n_seg,
        e,
        e2,
        vb,
        0,
        np.empty((n_agents, 2), np.float32),
        np.empty(out[6].shape[1], np.float32),
        np.empty(out[6].shape[1], np.int64),
        np.empty((n_seg, 4), np.float32),
        np.empty(out[10].shape[1], np.float32),
        np.empty(out[10].shape[1], np.int64),
        *out,
    )


@nb.njit(cache=True)
def observe_batch_kernel(
    pos,
    vel,
    goal,
    v_max,
    heading,
    rad,
    observers,
    rng,
    sees_robots,
    is_robot,
    active,
    segs,
    n_seg,
    e,
    e2,
    vb,
    *out,
):  # pragma: no cover - compiled
    """``B`` worlds' observers, world-major: ``pos`` ``(B, A, 2)`` ..., ``n_seg[b]`` walls each."""
    n_agents = pos.shape[1]
    s_max = segs.shape[1]
    n = observers.shape[0]
    pos32 = np.empty((n_agents, 2), np.float32)
    dist_sq = np.empty(out[6].shape[1], np.float32)
    order = np.empty(out[6].shape[1], np.int64)
    seg32 = np.empty((s_max, 4), np.float32)
    seg_dist = np.empty(out[10].shape[1], np.float32)
    seg_order = np.empty(out[10].shape[1], np.int64)
    for b in range(pos.shape[0]):
        ns = n_seg[b]
        if ns < 0 or ns > s_max:
            raise IndexError("n_segments out of range")
        fill_world(
            pos[b],
            vel[b],
            goal[b],
            v_max[b],
            heading[b],
            rad[b],
            observers,
            rng[b],
            sees_robots[b],
            is_robot[b],
            active[b],
            segs[b],
            ns,
            e,
            e2,
            vb,
            b * n,
            pos32,
            dist_sq,
            order,
            seg32,
            seg_dist,
            seg_order,
            *out,
        )
