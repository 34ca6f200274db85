"""Declared memory layouts: offsets from one declaration, read by numba as constants."""

import numpy as np
import pytest
from numba import njit

from seat_env.layout import Layout

DEMO = Layout("demo", ("a", "one slot"), ("block", 3, "three slots"), ("b", "after the block"),
              tail=("rest", "the rest"))


def test_offsets_blocks_tail_and_slices():
    assert (DEMO.a, DEMO.block, DEMO.block_end, DEMO.b, DEMO.rest, DEMO.size) == (0, 1, 4, 4, 5, 5)
    assert DEMO.names == ("a", "block", "b")
    v = np.arange(9.0)
    assert list(v[DEMO.slice("block")]) == [1.0, 2.0, 3.0]
    assert list(v[DEMO.slice("b")]) == [4.0] and list(v[DEMO.slice("rest")]) == [5.0, 6.0, 7.0, 8.0]
    more = DEMO.extended("more", ("c", "next"))
    assert (more.a, more.block, more.b, more.c, more.size) == (0, 1, 4, 5, 6) and more.tail_name is None
    assert "block" in DEMO.describe() and "1-3" in DEMO.describe()


@pytest.mark.parametrize("slots", [(("a", "x"), ("a", "again")), (("size", "reserved"),), (("_x", "private"),),
                                   (("class", "keyword"),), (("a", 0, "empty"),), (("a",),),
                                   (("block", 2, "x"), ("block_end", "clash"))])
def test_bad_declarations_are_refused(slots):
    with pytest.raises(ValueError):
        Layout("bad", *slots)


@njit(cache=False)
def _static_index(v):
    t = (v[DEMO.a], 7)  # a heterogeneous tuple: numba types it only with a constant index
    return t[DEMO.a] + v[DEMO.block + 2] + v[DEMO.rest]


def test_numba_reads_a_slot_as_a_compile_time_constant():
    v = np.arange(9.0)
    assert _static_index(v) == 0.0 + 3.0 + 5.0


def test_the_kernels_layouts():
    from seat_env.control import LAW
    from seat_env.plant.kernel import N_INTEGRATED, PARAM, STATE, TRAJECTORY
    from seat_env.rewards import STEP_STATS
    from seat_env.sensors import OBS, OBS_LIMITS, OBS_NAMES
    from seat_env.simulate import LOOP_STATE, RECORD, VECTOR_FLAG, VECTOR_RESULT, WORKSPACE

    assert PARAM.size == 40 and N_INTEGRATED == 9 and STATE.delay_line == 12
    assert OBS.size == len(OBS_LIMITS) == len(OBS_NAMES) == 6 and LAW.size == 7 and STEP_STATS.size == 9
    assert RECORD.names == TRAJECTORY.names + ("u",) and RECORD.u == TRAJECTORY.size
    assert LOOP_STATE.k1_end - LOOP_STATE.k1 == N_INTEGRATED and LOOP_STATE.law_state == LOOP_STATE.size
    assert WORKSPACE.plant_state == WORKSPACE.size and WORKSPACE.params_end - WORKSPACE.params == PARAM.size
    assert VECTOR_RESULT.names == ("reward", "reward_wd", "reward_stop", "u_applied", "s_tx_mm")
    assert VECTOR_FLAG.names == ("u_clipped", "stop_contact", "truncated", "terminated")
