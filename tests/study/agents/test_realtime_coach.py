"""Real-time COACH (Algorithm 1) on hand-computed steps."""

import numpy as np
import pytest

from study.agents.realtime_coach import RealtimeCoach, RealtimeCoachConfig


def agent(**kw):
    cfg = RealtimeCoachConfig(**{"alpha": 0.5, "delay": 1, "bias_init": 0.0, **kw})
    return RealtimeCoach(2, 3, cfg, np.random.default_rng(0))


X0, X1 = np.array([1.0, 0.5]), np.array([0.0, 1.0])


def test_uniform_policy_at_start_and_preference_is_linear_plus_tanh_bias():
    a = agent()
    np.testing.assert_allclose(a.probs(X0), [1 / 3] * 3)
    a.model.W[1] = [2.0, 0.0]
    a.model.theta[1] = 0.5
    np.testing.assert_allclose(a.model.values(X0), [0.0, 2.0 + np.tanh(0.5), 0.0])


def test_feedback_is_credited_d_steps_back_along_the_preference_gradient():
    a = agent()
    a.history.append((X0, 2))
    a.learn([(0.0, 1.0)], 0.0)  # nothing d = 1 steps back yet: no change
    assert not a.model.W.any()
    a.history.append((X1, 0))
    a.learn([(0.0, 1.0)], 0.0)  # credits (X0, a=2): W[2] += alpha f x0, theta[2] += alpha f sech^2(0)
    np.testing.assert_allclose(a.model.W, [[0, 0], [0, 0], [0.5, 0.25]])
    np.testing.assert_allclose(a.model.theta, [0, 0, 0.5])


def test_reward_aggregation_sums_the_step_feedback():
    a = agent()
    a.history.extend([(X0, 2), (X1, 0)])
    a.learn([(0.0, 1.0), (0.0, 1.0), (0.0, -1.0)], 0.0)  # f = +1
    np.testing.assert_allclose(a.model.W[2], [0.5, 0.25])


def test_policy_gradient_option_is_grad_log_pi():
    a = agent(update="policy_gradient")
    a.history.extend([(X0, 2), (X1, 0)])
    a.learn([(0.0, 1.0)], 0.0)
    # grad log pi(a=2) = (onehot - pi) x, pi uniform: +2/3 for a = 2, -1/3 for the others
    np.testing.assert_allclose(a.model.W, 0.5 * np.outer([-1 / 3, -1 / 3, 2 / 3], X0))
    np.testing.assert_allclose(a.model.theta, 0.5 * np.array([-1 / 3, -1 / 3, 2 / 3]))


def test_traces_decay_and_the_feedback_value_picks_the_trace():
    a = agent(trace="accumulating", lambdas=(0.5, 0.9))
    a.history.extend([(X0, 2), (X1, 0)])
    a.learn([], 0.0)  # traces: e = g(X0, 2), no feedback
    a.history.append((X1, 1))
    W0 = a.model.W.copy()
    a.learn([(0.0, 4.0)], 0.0)  # +4 -> long trace: e = 0.9 g(X0, 2) + g(X1, 0)
    expect = np.zeros((3, 2))
    expect[2] = 0.9 * X0
    expect[0] = X1
    np.testing.assert_allclose(a.model.W - W0, 0.5 * 4.0 * expect)
    assert a.select_trace([1.0, -1.0]) == 0 and a.select_trace([1.0, 4.0]) == 1


def test_replacing_trace_clears_other_actions_on_active_features():
    a = agent(trace="replacing", lambdas=(0.5, 0.5))
    a.history.extend([(np.array([1.0, 0.0]), 2), (X1, 0)])
    a.learn([], 0.0)
    a.history.append((X1, 1))
    a.learn([], 0.0)  # second credited step: (X1, a=0)
    # feature 0 untouched by X1: a=2's entry decays; feature 1 now belongs to a=0 only
    np.testing.assert_allclose(a.eW[0], [[0, 1], [0, 0], [0.5, 0]])


def test_replacing_bias_trace_holds_only_the_credited_decisions_bias_gradient():
    acc, rep = agent(trace="accumulating"), agent(trace="accumulating", bias_trace="replacing")
    for a in (acc, rep):
        a.history.extend([(X0, 2), (X1, 2)])
        a.learn([], 0.0)  # credits (X0, 2): bias traces [0, 0, 1]
        a.history.append((X1, 2))
        a.learn([(0.0, 1.0)], 0.0)  # credits (X1, 2) and applies +1
    # accumulating: the bias trace is lambda * 1 + 1; replacing: just the newest 1
    np.testing.assert_allclose(acc.model.theta, [0, 0, 0.5 * (0.95 + 1.0)])
    np.testing.assert_allclose(rep.model.theta, [0, 0, 0.5])
    np.testing.assert_allclose(rep.model.W, acc.model.W)  # the feature trace is unchanged
    with pytest.raises(ValueError, match="bias_trace"):
        agent(bias_trace="sometimes")


def test_acting_samples_from_pi_and_greedy_takes_the_argmax():
    a = agent()
    a.model.W[1] = [3.0, 0.0]
    picks = [a.act(X0) for _ in range(400)]
    share = np.mean(np.asarray(picks) == 1)
    assert share == pytest.approx(a.probs(X0)[1], abs=0.06)
    assert {a.act(X0, greedy=True) for _ in range(10)} == {1}


def test_save_and_load_round_trip(tmp_path):
    from study.robot.learners import load_agent, save_agent

    a = agent()
    a.model.W[:] = np.arange(6).reshape(3, 2)
    save_agent(a, tmp_path / "coach.npz")
    b = load_agent(tmp_path / "coach.npz")
    np.testing.assert_allclose(b.model.W, a.model.W)
    np.testing.assert_allclose(b.model.theta, a.model.theta)
    assert b.config == a.config


def test_learn_reports_the_trace_the_credited_decision_and_its_probabilities():
    a = agent(lambdas=(0.5, 0.9))
    a.history.append((X0, 2))
    assert a.learn([], 0.0) is None                       # no press: nothing to report
    nothing_back = a.learn([(0.0, 1.0)], 0.0)
    assert nothing_back.feedback == 1.0 and nothing_back.back is None and nothing_back.probs is None
    a.history.append((X1, 0))
    before = a.probs(X0)
    c = a.learn([(0.0, 1.0), (0.0, 4.0)], 0.0)
    assert (c.feedback, c.back, c.trace) == (5.0, 1, 0.9)  # a +4 in the step picks the long trace
    np.testing.assert_allclose(c.probs, before)            # at the credited decision, before the update
    assert a.probs(X0)[2] > before[2]


def test_decaying_traces_are_flushed_to_zero_before_they_turn_subnormal():
    a = agent(trace="accumulating", lambdas=(0.5, 0.5))
    a.history.extend([(X0, 2), (X1, 0)])
    a.learn([], 0.0)
    for _ in range(1040):               # 0.5 ** 1040 ~ 1e-313: a subnormal, were it kept
        a.history.append((np.zeros(2), 1))
        a.learn([], 0.0)
    assert 0.0 < 0.5 ** 1040 < np.finfo(float).tiny
    assert a.eW[0, 2, 0] == 0.0
    for e in (a.eW, a.etheta):
        assert not np.any((e != 0.0) & (np.abs(e) < np.finfo(float).tiny))


def test_the_authors_trace_decays_and_as_coded_it_never_does():
    """One replacing trace over binary tiles: a tile seen once and not since keeps the action taken while it
    was on, decayed by lambda per step (the authors' FullReplaceParametricControlTrace as intended); with
    lambda 1 (as coded: the decay is computed and never stored) it keeps it at full weight for the bout."""
    seen_once, later = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    for lam, want in ((0.95, 0.95 ** 4), (1.0, 1.0)):
        a = agent(trace="replacing", lambdas=(lam, lam), delay=0)
        a.history.append((seen_once, 2))
        a.learn([], 0.0)
        for _ in range(4):                     # four more steps on the other tile, action 0
            a.history.append((later, 0))
            a.learn([], 0.0)
        assert a.eW[0, 2, 0] == pytest.approx(want) and a.eW[0, 0, 1] == 1.0
        assert a.eW[0, :, 0].tolist().count(0.0) == 2  # no other action holds the tile seen once
        a.history.append((later, 0))
        a.learn([(0.0, -1.0)], 0.0)                        # a -1 now also punishes action 2 on the tile seen once
        assert a.model.W[2, 0] == pytest.approx(-0.5 * lam * want)


def test_on_the_tiles_one_press_moves_the_credited_preference_by_about_alpha_times_four():
    """Three tiles on per visible object plus the bias (gradient 1 at theta 0): 0.1 x (3 + 1) = 0.4."""
    from study.robot.turtlebot import ROTATE_CCW, RobotConfig, TurtleBotEnv

    env = TurtleBotEnv(config=RobotConfig(features="tiles"))
    env.reset(seed=0, options={"robot": (0.0, 0.0, 0.0), "ball": (1.2, 0.3), "cylinder": None})
    x = env.features()
    a = RealtimeCoach(72, 5, RealtimeCoachConfig(trace="replacing", lambdas=(0.95, 0.95), delay=5, bias_init=0.0),
                      np.random.default_rng(0))
    before = a.model.values(x)
    for _ in range(6):
        a.history.append((x, ROTATE_CCW))
        a.learn([], 0.0)
    a.history.append((x, ROTATE_CCW))
    a.learn([(0.0, 1.0)], 0.0)
    change = a.model.values(x) - before
    assert x.sum() == 3
    assert change[ROTATE_CCW] == pytest.approx(0.1 * 3 + np.tanh(0.1)) and not np.delete(change, ROTATE_CCW).any()


# ---------------------------------------------------------------- the live reading's settings (issue 28)
def test_hold_keeps_each_sampled_action_for_hold_decisions():
    a = agent(hold=4)
    picks = [a.act(X0) for _ in range(40)]
    for i in range(0, 40, 4):  # each draw is held for 4 decisions, then a new draw
        assert len(set(picks[i:i + 4])) == 1
    assert len(set(picks)) > 1
    a.reset_traces()           # a pause ends the hold: the next decision is a fresh draw
    assert a.held_left == 0


def test_window_credit_spreads_a_press_evenly_over_the_window_on_a_constructed_history():
    """History, oldest first: (X0, 2) (X0, 2) (X1, 0) (X1, 1); window (1, 2): the decisions 1 and 2 back,
    (X1, 0) and (X0, 2). Preference gradient: W[a] += alpha f x / 2 for each, theta[a] += alpha f / 2."""
    a = agent(credit="window", window=(1, 2))
    a.history.extend([(X0, 2), (X0, 2), (X1, 0), (X1, 1)])
    c = a.learn([(0.0, -1.0)], 0.0)
    expect_W = np.zeros((3, 2))
    expect_W[0] = -0.5 * X1 / 2
    expect_W[2] = -0.5 * X0 / 2
    np.testing.assert_allclose(a.model.W, expect_W)
    np.testing.assert_allclose(a.model.theta, [-0.25, 0, -0.25])
    assert c.feedback == -1.0 and c.trace is None and c.action in (0, 2) and c.back in (1, 2)


def test_window_credit_names_the_windows_most_frequent_action_and_its_middle_decision():
    a = agent(credit="window", window=(0, 3))
    a.history.extend([(X0, 1), (X0, 1), (X0, 1), (X1, 0)])  # 0 back: action 0; 1-3 back: action 1
    c = a.learn([(0.0, 1.0)], 0.0)
    assert (c.action, c.back) == (1, 2)


def test_a_plus4_under_window_credit_still_uses_the_long_trace():
    w, t = agent(credit="window", window=(0, 3), lambdas=(0.5, 0.9)), agent(lambdas=(0.5, 0.9))
    for a in (w, t):
        a.history.extend([(X0, 2), (X1, 0)])
        a.learn([(0.0, 4.0)], 0.0)
    np.testing.assert_allclose(w.model.W, t.model.W)


def test_normalized_step_divides_each_gradient_by_one_plus_the_squared_norm():
    raw, norm = agent(), agent(step="normalized")
    for a in (raw, norm):
        a.history.extend([(X0, 2), (X1, 0)])
        a.learn([(0.0, 1.0)], 0.0)
    np.testing.assert_allclose(norm.model.W, raw.model.W / (1 + X0 @ X0))
    np.testing.assert_allclose(norm.model.theta, raw.model.theta / (1 + X0 @ X0))


def test_the_live_settings_are_checked():
    for bad in ({"hold": 0}, {"credit": "somewhere"}, {"window": (5, 2)}, {"step": "huge"}):
        with pytest.raises(ValueError):
            agent(**bad)


def test_run_credit_takes_the_run_of_one_action_holding_the_decision_window0_back():
    """History, oldest first: (X0,1) (X0,2) (X1,2) (X1,2) (X0,3); window (1, 4): the decision 1 back is (X1, 2),
    whose run of action 2 is the decisions 1-3 back; g(x, 2) of each, averaged: W[2] += alpha f (X1+X1+X0)/3."""
    a = agent(credit="run", window=(1, 4))
    a.history.extend([(X0, 1), (X0, 2), (X1, 2), (X1, 2), (X0, 3)])
    c = a.learn([(0.0, 1.0)], 0.0)
    expect = np.zeros((3 + 2, 2))[:3]
    expect[2] = 0.5 * (X1 + X1 + X0) / 3
    np.testing.assert_allclose(a.model.W, expect)
    np.testing.assert_allclose(a.model.theta, [0, 0, 0.5])
    assert (c.action, c.back) == (2, 3)  # the run's onset, three decisions back


def test_bias_step_scales_only_the_biases_gradient():
    full, small = agent(), agent(bias_step=0.2)
    for a in (full, small):
        a.history.extend([(X0, 2), (X1, 0)])
        a.learn([(0.0, 1.0)], 0.0)
    np.testing.assert_allclose(small.model.W, full.model.W)
    np.testing.assert_allclose(small.model.theta, 0.2 * full.model.theta)


def test_redraw_ends_the_hold_on_a_minus_one_only():
    a = agent(hold=50, redraw=True)
    for _ in range(3):
        a.act(X0)
    a.learn([(0.0, 1.0)], 0.0)
    assert a.held_left == 47            # a +1 leaves the hold running
    a.learn([(0.0, -1.0)], 0.0)
    assert a.held_left == 0             # a -1: the next decision draws afresh


def test_punish_preference_lowers_only_the_credited_actions_preference_and_leaves_a_plus_one_alone():
    """Window credit over (X0, 1) and (X1, 1), policy gradient: a -1 under punish="preference" moves row 1 of W
    by -alpha (X0 + X1) / 2 and the bias of action 1 alone (grad h_1), where the gradient update would also raise
    actions 0 and 2; a +1 is the policy gradient either way."""
    def trained(punish, value):
        a = agent(credit="window", window=(0, 1), update="policy_gradient", punish=punish)
        a.history.extend([(X0, 1), (X1, 1)])
        a.learn([(0.0, value)], 0.0)
        return a

    np_, pg = trained("preference", -1.0), trained("gradient", -1.0)
    expect = np.zeros((3, 2))
    expect[1] = -0.5 * (X0 + X1) / 2
    np.testing.assert_allclose(np_.model.W, expect)
    np.testing.assert_allclose(np_.model.theta, [0.0, -0.5, 0.0])
    assert (pg.model.W[0] > 0).any() and (pg.model.W[2] > 0).any()
    np.testing.assert_allclose(trained("preference", 1.0).model.W, trained("gradient", 1.0).model.W)


def test_punish_step_scales_a_minus_one_and_leaves_a_plus_one_alone():
    """punish_step = 0.25 (tried for the live reading, left out): a -1 under window credit moves the parameters a
    quarter as far as at 1, a +1 as far; the credit reports the step's feedback as scaled."""
    def trained(value, **kw):
        a = agent(credit="window", window=(0, 1), update="policy_gradient", **kw)
        a.history.extend([(X0, 1), (X1, 2)])
        return a, a.learn([(0.0, value)], 0.0)

    (full, _), (quarter, credit) = trained(-1.0), trained(-1.0, punish_step=0.25)
    np.testing.assert_allclose(quarter.model.W, 0.25 * full.model.W)
    np.testing.assert_allclose(quarter.model.theta, 0.25 * full.model.theta)
    assert credit.feedback == -1.0
    np.testing.assert_allclose(trained(1.0, punish_step=0.25)[0].model.W, trained(1.0)[0].model.W)
    with pytest.raises(ValueError, match="punish_step"):
        RealtimeCoachConfig(punish_step=1.5)


def test_held_noise_keeps_the_drawn_number_and_lets_each_state_pick_its_action():
    """hold = 3, held = "noise": one uniform number per three decisions, each decision taking the action it picks
    under that decision's pi; so the robot turns where pi is sure of it and drives on where pi is sure of that."""
    a = agent(hold=3, held="noise")
    a.model.W[:] = [[8.0, 0.0], [0.0, 0.0], [0.0, 8.0]]     # X0 (mostly feature 0): action 0; X1: action 2
    u = np.random.default_rng(0).random()                   # the agent's generator's first number
    acted = [a.act(x) for x in (X0, X1, X0, X1)]
    assert acted[:3] == [0, 2, 0]                           # one number, three states' own choices
    assert a.held_u != u                                    # the fourth decision drew a new number
    probs = a.probs(X1)
    assert acted[3] == int(np.searchsorted(np.cumsum(probs), a.held_u * probs.sum(), side="right"))
    with pytest.raises(ValueError, match="held"):
        RealtimeCoachConfig(held="policy")


def _grad_log_pi(a, x, action, normalized=False, bias_step=1.0):
    """grad log pi(action | x) for W and theta at the agent's present parameters, by hand (over 1 + |x|^2 when
    `normalized`, the biases' part times `bias_step`), and pi(action | x)."""
    h = a.model.W @ x + np.tanh(a.model.theta)
    p = np.exp(h - h.max())
    p /= p.sum()
    coef = -p
    coef[action] += 1.0
    if normalized:
        coef /= 1.0 + x @ x
    return np.outer(coef, x), coef * (1.0 - np.tanh(a.model.theta) ** 2) * bias_step, p[action]


REHEARSALS = {
    "one decision a press, fixed step": ({}, (0, 0), 1.0),
    "three decisions a press, normalized, small bias step, half a -1": (
        {"step": "normalized", "bias_step": 0.05, "punish_step": 0.5}, (0, 2), 0.5),
}


@pytest.mark.parametrize("case", REHEARSALS)
def test_rehearsal_steps_every_kept_press_again_at_the_present_parameters_on_a_constructed_history(case):
    """rehearse = 2, rehearse_step = 0.5: after each press (its own step first: the mean over its window's
    decisions), every kept press (the newest included) steps again along its mean grad log pi at the parameters as
    they are then, at half its own step; a -1 along grad log(1 - pi) = -pi / (1 - pi) grad log pi. A third press
    pushes the first out. All by hand, with the live reading's normalized step, bias step and punish step too."""
    extra, window, punish_step = REHEARSALS[case]
    normalized, bias_step = extra.get("step") == "normalized", extra.get("bias_step", 1.0)
    a = agent(credit="window", window=window, update="policy_gradient", rehearse=2, rehearse_step=0.5, delay=0,
              **extra)
    ref = agent()
    grad = lambda x, act: _grad_log_pi(ref, x, act, normalized, bias_step)  # noqa: E731
    span = window[1] - window[0] + 1
    kept = []

    def press(decisions, value):
        for d in decisions:
            a.history.append(d)
        a.learn([(0.0, value)], 0.0)
        step = 0.5 * value * (punish_step if value < 0 else 1.0)          # alpha 0.5
        held = decisions[::-1][window[0]:window[1] + 1]
        gW, gth = sum(grad(x, act)[0] for x, act in held), sum(grad(x, act)[1] for x, act in held)
        ref.model.W += step * gW / span
        ref.model.theta += step * gth / span
        kept.append((held, step))
        del kept[:-2]
        dW, dth = np.zeros_like(ref.model.W), np.zeros_like(ref.model.theta)
        for k_held, k_step in kept:                                       # all at the same parameters
            for x, act in k_held:
                gW, gth, p = grad(x, act)
                scale = 0.5 * k_step / span * (1.0 if k_step > 0 else p / (1.0 - p))
                dW, dth = dW + scale * gW, dth + scale * gth
        ref.model.W += dW
        ref.model.theta += dth
        np.testing.assert_allclose(a.model.W, ref.model.W, rtol=1e-12, atol=1e-15)
        np.testing.assert_allclose(a.model.theta, ref.model.theta, rtol=1e-12, atol=1e-15)

    press([(X0, 1), (X1, 1), (X0, 1)][-span:], 1.0)
    press([(X1, 2), (X0, 2), (X1, 0)][-span:], -1.0)
    press([(X1, 0), (X0, 1), (X1, 0)][-span:], 1.0)
    assert len(a.kept) == 2
    a.reset_traces()                      # a pause forgets the traces, not the presses
    assert len(a.kept) == 2


def test_a_rehearsed_press_fades_as_pi_agrees_with_it_and_a_bounded_minus_one_as_pi_drops_the_action():
    """Rehearsed again and again, a +1 on an action pi is sure of moves it no more (grad log pi fades as pi(a)
    nears one); a -1 on an action pi has dropped moves nothing under "bounded", where along -grad log pi it
    would go on pushing pi(a) towards zero with nearly the whole step."""
    def rehearsed(value, W0, **kw):
        a = agent(credit="window", window=(0, 0), update="policy_gradient", rehearse=1, rehearse_step=1.0, **kw)
        a.model.W[:] = W0
        a.kept.append((np.array([X0]), np.array([1]), value))
        before = a.model.W.copy()
        a.rehearse_kept(np.array([X0]), np.array([1]), value)  # the same press twice: kept holds only the latest
        return np.abs(a.model.W - before).sum()

    sure_of_1 = np.array([[0.0, 0.0], [20.0, 0.0], [0.0, 0.0]])
    dropped_1 = -sure_of_1
    assert rehearsed(1.0, sure_of_1) < 1e-6
    assert rehearsed(-1.0, dropped_1) < 1e-6
    assert rehearsed(-1.0, dropped_1, rehearse_punish="gradient") > 0.9 * 2 * np.abs(X0).sum()
    for bad in ({"rehearse": -1}, {"rehearse_step": 2.0}, {"rehearse_punish": "forever"}):
        with pytest.raises(ValueError, match="rehearse"):
            agent(**bad)


def test_rehearsal_keeps_the_run_a_press_was_credited_to_and_nothing_under_the_traces():
    """Under run credit the press kept is the run it was credited to (every decision of it); under Algorithm 1's
    traces nothing is kept, so the setting changes nothing there."""
    run = agent(credit="run", window=(1, 3), update="policy_gradient", rehearse=4, delay=0)
    run.history.extend([(X1, 0), (X0, 2), (X0, 2), (X1, 1)])   # 1-2 back: the run of action 2
    run.learn([(0.0, 1.0)], 0.0)
    (X, A, step), = run.kept
    assert A.tolist() == [2, 2] and step == 0.5
    traced, plain = agent(rehearse=4), agent()
    for a in (traced, plain):
        a.history.extend([(X0, 2), (X1, 0)])
        a.learn([(0.0, 1.0)], 0.0)
    assert not traced.kept
    np.testing.assert_array_equal(traced.model.W, plain.model.W)
