"""The shared pieces of lfd_envs: the context box, the movement spec, the validation family."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from lfd_envs.context_box import ContextBox
from lfd_envs.records import Trajectory
from lfd_envs.task import MovementSpec
from lfd_envs.validation import as_float_array, check_int, check_matrix, check_vector


def test_grid_is_the_thesis_formula_with_exact_corners() -> None:
    box = ContextBox([0.05, 0.05], [1.0, 1.0])
    grid = box.grid(20)
    axis = 0.05 + 0.95 * np.arange(20) / 19  # the thesis's C (4.6.1)
    first, second = np.meshgrid(axis, axis, indexing="ij")
    np.testing.assert_array_equal(grid, np.column_stack([first.ravel(), second.ravel()]))
    odd = ContextBox([0.3, -0.35], [1.3, 0.35]).grid(5)
    assert odd.max(axis=0).tolist() == [1.3, 0.35] and odd.min(axis=0).tolist() == [0.3, -0.35]
    assert np.all(ContextBox([0.3, -0.35], [1.3, 0.35]).contains(odd))


@given(st.integers(1, 6), st.integers(1, 4))
def test_grid_has_every_combination_once(n: int, dims: int) -> None:
    grid = ContextBox(np.zeros(dims), np.ones(dims)).grid(n)
    assert grid.shape == (n**dims, dims)
    assert len(np.unique(grid, axis=0)) == n**dims


def test_sample_is_one_uniform_draw() -> None:
    box = ContextBox([0.0, -1.0], [1.0, 1.0])
    a, b = np.random.default_rng(3), np.random.default_rng(3)
    np.testing.assert_array_equal(box.sample(a), b.uniform(box.low, box.high))
    np.testing.assert_array_equal(box.sample(a, 4), b.uniform(box.low, box.high, size=(4, 2)))
    np.testing.assert_allclose(box.to_unit(box.high), [1.0, 1.0])


def test_validation_messages_name_the_argument_and_the_range() -> None:
    box = ContextBox([0.0], [1.0], owner="lfd/Env-v0")
    assert box.validate(0.5).tolist() == [0.5]
    with pytest.raises(
        ValueError, match=r"outside the valid range \[\[0.0\], \[1.0\]\] for lfd/Env"
    ):
        box.validate([1.5])
    with pytest.raises(ValueError, match=r"context has shape \(2,\), expected \(1,\)"):
        box.validate([0.1, 0.2])
    with pytest.raises(ValueError, match=r"initial has 1 rows outside the context box"):
        box.validate_many([0.2, 1.2], name="initial")
    with pytest.raises(ValueError, match=r"row 1"):
        box.validate_many([[0.2], [np.nan]])
    with pytest.raises(TypeError, match="context must be numbers"):
        box.validate("0.5")
    with pytest.raises(ValueError, match="must be below high"):
        ContextBox([1.0], [0.0])
    with pytest.raises(ValueError, match="read-only"):
        box.low[0] = 2.0


def test_validation_family_refuses_what_numpy_would_mangle() -> None:
    with pytest.raises(TypeError, match="rectangular array"):
        as_float_array([[1.0, 2.0], [3.0]], name="Y")
    with pytest.raises(TypeError, match="must be numbers"):
        check_vector({"a": 1}, 1, name="action")
    with pytest.raises(ValueError, match=r"gains contains NaN or inf .* at index \[1\]"):
        check_vector([1.0, np.inf], 2, name="gains")
    np.testing.assert_array_equal(check_vector(2.0, 3, name="k", broadcast_scalar=True), [2.0] * 3)
    assert check_matrix([1.0, 2.0], 2, name="x").shape == (1, 2)
    assert check_matrix([1.0, 2.0], 1, name="x").shape == (2, 1)
    with pytest.raises(TypeError, match="must be an integer"):
        check_int(2.5, name="n")
    with pytest.raises(ValueError, match="must be >= 1"):
        check_int(0, name="n", minimum=1)


def test_movement_spec_names_the_column_and_its_range() -> None:
    spec = MovementSpec(("tilt",), np.zeros(1), np.ones(1), tolerance=0.1)
    time = np.linspace(0.0, 1.0, 5)
    ok = Trajectory(time, np.linspace(-0.05, 1.05, 5)[:, None], ("tilt",))
    assert spec.check(ok, "owner").shape == (5, 1)
    bad = Trajectory(time, np.linspace(0.0, 1.2, 5)[:, None], ("tilt",))
    with pytest.raises(
        ValueError, match=r"tilt of the movement leaves its range \[0.0000, 1.0000\]"
    ):
        spec.check(bad, "owner")
    with pytest.raises(ValueError, match=r"lacks columns \['tilt'\]"):
        spec.check(Trajectory(time, np.zeros((5, 1)), ("x",)), "owner")


@pytest.mark.parametrize("side", ["low", "high"])
def test_the_boundary_is_exact_and_the_tolerance_is_honoured(side: str) -> None:
    """Every face of the box, on each path (one context, a batch, contains).

    A bound widened or narrowed by any amount above 1e-9, or a tolerance applied
    twice or not at all, fails here.
    """
    box = ContextBox([0.0, -1.0, 2.0], [1.0, 0.5, 3.0])
    for dim in range(3):
        edge = (box.low if side == "low" else box.high).copy()
        outward = -1.0 if side == "low" else 1.0
        inside = (box.low + box.high) / 2
        at, beyond, far = inside.copy(), inside.copy(), inside.copy()
        at[dim] = edge[dim]
        beyond[dim] = edge[dim] + outward * 1e-9
        far[dim] = edge[dim] + outward * 2e-3
        np.testing.assert_array_equal(box.validate(at), at)  # the face itself is inside
        with pytest.raises(ValueError, match="outside the valid range"):
            box.validate(beyond)
        with pytest.raises(ValueError, match="1 rows outside the context box"):
            box.validate_many([inside, beyond])
        assert box.contains(np.array([at, beyond])).tolist() == [True, False]
        np.testing.assert_array_equal(box.validate(far, tolerance=2e-3 + 1e-12), far)
        with pytest.raises(ValueError, match="outside the valid range"):
            box.validate(far, tolerance=2e-3 - 1e-9)
        assert box.validate_many([far], tolerance=2.001e-3).shape == (1, 3)
        assert box.contains(far[None], tolerance=1.999e-3).tolist() == [False]
        np.testing.assert_array_equal(box.validate(far, inside=False), far)
