"""Block-drawn noise streams give the one-at-a-time draws and leave each generator where they would."""

import numpy as np

from flutter_env.envs.noise import NormalStreams


def test_blocks_match_one_at_a_time_draws_across_refills_syncs_and_reseeds():
    n = 3
    ref = [np.random.default_rng(10 + i) for i in range(n)]
    streams = NormalStreams([np.random.default_rng(10 + i) for i in range(n)], block=6)
    plan = np.random.default_rng(0)
    for episode in range(6):
        for _ in range(int(plan.integers(0, 9))):  # 0..8 frames: within, at and beyond a block
            rows = np.flatnonzero(plan.random(n) < 0.7)
            got = streams.pairs(rows)
            want = np.array([[ref[i].standard_normal(), ref[i].standard_normal()] for i in rows])
            want = want.reshape(-1, 2)
            np.testing.assert_array_equal(got, want)
        for i in range(n):  # a reset: the generator serves a scenario draw
            streams.sync(i)
            assert streams.rngs[i].random() == ref[i].random()
        if episode == 3:  # a reseed of stream 1 mid-block
            streams.pairs(np.array([1]))
            streams.replace(1, np.random.default_rng(99))
            ref[1] = np.random.default_rng(99)
