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


def test_messages_without_an_owner_end_at_the_range() -> None:
    """A box without an owner names none: nothing (not " for None") follows the range."""
    box = ContextBox([0.0, 1.0], [1.0, 2.0])
    with pytest.raises(ValueError) as error:
        box.validate([2.0, 1.5])
    assert (
        str(error.value) == "context [2.0, 1.5] is outside the valid range [[0.0, 1.0], [1.0, 2.0]]"
    )
    with pytest.raises(ValueError) as error:
        box.validate_many([[0.5, 1.5], [0.5, 2.5]])
    assert str(error.value).endswith("first: row 1 = [0.5, 2.5])")


def test_a_batch_names_its_argument_shape_and_row_count() -> None:
    """Each check of ``validate_many``: its default name, the shape, ``min_rows``, the owner.

    An empty batch is valid by default (``min_rows=0``); a batch of the wrong width, of
    too few rows, or of strings is refused with the batch's name and the box's owner.
    """
    box = ContextBox([0.0, 0.0, 0.0], [1.0, 1.0, 1.0], owner="lfd/Box-v0")
    assert box.validate_many(np.zeros((0, 3))).shape == (0, 3)
    with pytest.raises(
        ValueError, match=r"^contexts has shape \(4, 2\), expected \(n, 3\) for lfd/Box-v0$"
    ):
        box.validate_many(np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"^contexts has shape \(2, 3, 1\), expected \(n, 3\)"):
        box.validate_many(np.zeros((2, 3, 1)))
    rows = np.full((2, 3), 0.5)
    with pytest.raises(
        ValueError, match=r"^initial needs at least 3 contexts, found 2 for lfd/Box-v0$"
    ):
        box.validate_many(rows, name="initial", min_rows=3)
    np.testing.assert_array_equal(box.validate_many(rows, min_rows=2), rows)
    with pytest.raises(TypeError, match=r"^lfd/Box-v0: initial must be numbers"):
        box.validate_many("0.5", name="initial")
    copy = box.validate_many(rows)
    assert not np.shares_memory(copy, rows)


def test_grid_refuses_counts_that_are_not_positive_integers_and_centres_a_single_point() -> None:
    box = ContextBox([0.0, 1.0], [2.0, 5.0])
    np.testing.assert_array_equal(box.grid(1), [[1.0, 3.0]])  # the box's centre
    np.testing.assert_array_equal(box.grid([1, 3]), [[1.0, 1.0], [1.0, 3.0], [1.0, 5.0]])
    for bad in (0, -2, 2.5, [2, 1.5]):
        with pytest.raises(ValueError, match=r"^n_per_dim must be positive integers, found"):
            box.grid(bad)


def test_samples_fill_the_box_uniformly() -> None:
    """Monte Carlo: the mean and variance of uniform samples on [low, high].

    A box far from [0, 1] on every axis, so that a sampler that drops either bound (numpy's
    defaults are 0 and 1) fails; with 20000 samples the mean is within 1 % of the range (5
    standard errors).
    """
    box = ContextBox([2.0, -7.0], [3.0, -4.0])
    rng = np.random.default_rng(5)
    many = box.sample(rng, 20000)
    width = box.high - box.low
    assert np.all(np.abs(many.mean(axis=0) - (box.low + box.high) / 2) <= 0.01 * width)
    np.testing.assert_allclose(many.var(axis=0), width**2 / 12, rtol=0.03)
    assert np.all(box.contains(many))
    one = box.sample(rng)
    assert one.shape == (2,) and one.dtype == np.float64 and bool(box.contains(one)[0])
    np.testing.assert_allclose(box.to_unit(box.low), [-1.0, -1.0])
    np.testing.assert_allclose(box.to_unit([2.5, -5.5]), [0.0, 0.0])


# ------------------------------------------------------------ the validation family
def test_where_prefixes_the_owner_only_when_there_is_one() -> None:
    from lfd_envs.validation import where

    assert where("gains", "ProMP") == "ProMP: gains"
    assert where("gains") == "gains" and where("gains", "") == "gains"


@pytest.mark.parametrize(
    ("value", "found"),
    [("0.5", "str '0.5'"), (b"1", "bytes b'1'"), ({"a": 1}, "dict {'a': 1}"), (None, "NoneType")],
)
def test_non_numbers_are_named_with_their_type(value: object, found: str) -> None:
    with pytest.raises(TypeError) as error:
        as_float_array(value, name="Y", owner="ProMP")
    assert str(error.value).startswith(
        f"ProMP: Y must be numbers (an array-like of floats), found {found}"
    )


def test_as_float_array_converts_numbers_and_names_what_numpy_cannot() -> None:
    """Integers become float64; a long string is cut to 60 characters in the message."""
    converted = as_float_array([[1, 2], [3, 4]], name="x")
    assert converted.dtype == np.float64 and converted.tolist() == [[1.0, 2.0], [3.0, 4.0]]
    with pytest.raises(TypeError) as error:
        as_float_array("a" * 100, name="x")
    assert str(error.value).endswith("found str '" + "a" * 59)
    with pytest.raises(
        TypeError, match=r"^est: Y must be a rectangular array of numbers, found list"
    ):
        as_float_array([[1.0], [2.0, 3.0]], name="Y", owner="est")
    with pytest.raises(TypeError, match=r"^est: Y must be real numbers, found complex values$"):
        as_float_array([1.0, 2j], name="Y", owner="est")
    with pytest.raises(TypeError, match=r"^Y must be numbers .* found str '1.0' in a list$"):
        as_float_array(["1.0", "x"], name="Y")  # strings, even those float() reads


def test_check_finite_names_the_first_bad_index() -> None:
    from lfd_envs.validation import check_finite

    array = np.zeros((2, 3))
    array[1, 2], array[1, 0] = np.inf, np.nan
    with pytest.raises(ValueError) as error:
        check_finite(array, name="K", owner="est")
    assert str(error.value) == (
        "est: K contains NaN or inf (non-finite value nan at index [1, 0]): it must be finite"
    )
    with pytest.raises(
        ValueError, match=r"^x contains NaN or inf \(non-finite value inf at index \[\]\)"
    ):
        check_finite(np.array(np.inf), name="x")
    finite = np.ones(3)
    assert check_finite(finite, name="x") is finite


def test_check_vector_shapes_and_options() -> None:
    np.testing.assert_array_equal(check_vector([1, 2, 3, 4], name="v"), [1.0, 2.0, 3.0, 4.0])
    assert check_vector(2.0, 1, name="v").tolist() == [2.0]  # one number is a (1,) vector
    with pytest.raises(ValueError, match=r"^est: k has shape \(\), expected \(3,\)$"):
        check_vector(2.0, 3, name="k", owner="est")
    with pytest.raises(ValueError, match=r"^k has shape \(2, 2\), expected \(n,\)$"):
        check_vector(np.eye(2), name="k")
    with pytest.raises(ValueError, match=r"^k has shape \(2,\), expected \(3,\)$"):
        check_vector([1.0, 2.0], 3, name="k", broadcast_scalar=True)
    with pytest.raises(ValueError, match=r"^est: k contains NaN or inf"):
        check_vector([1.0, np.nan], 2, name="k", owner="est")
    assert np.isnan(check_vector([np.nan], 1, name="k", finite=False)[0])
    source = np.ones(3)
    assert not np.shares_memory(check_vector(source, 3, name="k"), source)


def test_check_matrix_reads_rows_and_names_the_expected_shape() -> None:
    assert check_matrix(2.0, 1, name="x").tolist() == [[2.0]]
    assert check_matrix([1.0, 2.0, 3.0], name="x").shape == (1, 3)  # one row of any width
    assert check_matrix(np.ones((4, 5)), name="x").shape == (4, 5)
    assert check_matrix(np.zeros((0, 2)), 2, name="x").shape == (0, 2)  # no minimum by default
    with pytest.raises(ValueError, match=r"^est: x has shape \(\), expected \(n, 2\) or \(2,\)$"):
        check_matrix(2.0, 2, name="x", owner="est")
    with pytest.raises(ValueError, match=r"^x has shape \(\), expected \(n, 1\)$"):
        check_matrix(2.0, 1, name="x", single_row=False)
    with pytest.raises(ValueError, match=r"^x has shape \(3,\), expected \(n, 2\) or \(2,\)$"):
        check_matrix([1.0, 2.0, 3.0], 2, name="x")
    with pytest.raises(ValueError, match=r"^x has shape \(2,\), expected \(n, 2\)$"):
        check_matrix([1.0, 2.0], 2, name="x", single_row=False)
    with pytest.raises(ValueError, match=r"^x has shape \(3,\), expected \(n, d\)$"):
        check_matrix([1.0, 2.0, 3.0], name="x", single_row=False)
    with pytest.raises(ValueError, match=r"^x has shape \(2, 2, 1\), expected \(n, d\)$"):
        check_matrix(np.zeros((2, 2, 1)), name="x")
    with pytest.raises(ValueError, match=r"^x has shape \(2, 3\), expected \(n, 1\)$"):
        check_matrix(np.zeros((2, 3)), 1, name="x")
    with pytest.raises(ValueError, match=r"^x has shape \(2, 3\), expected \(n, 2\) or \(2,\)$"):
        check_matrix(np.zeros((2, 3)), 2, name="x")
    with pytest.raises(ValueError, match=r"^est: x needs at least 3 rows, found 2$"):
        check_matrix(np.zeros((2, 5)), 5, name="x", owner="est", min_rows=3)
    assert check_matrix(np.zeros((3, 5)), 5, name="x", min_rows=3).shape == (3, 5)
    with pytest.raises(ValueError, match=r"^est: x contains NaN or inf"):
        check_matrix([[1.0, np.inf]], 2, name="x", owner="est")
    assert np.isinf(check_matrix([[1.0, np.inf]], 2, name="x", finite=False)[0, 1])
    with pytest.raises(TypeError, match=r"^est: x must be numbers"):
        check_matrix("1", 1, name="x", owner="est")
    source = np.ones((2, 2))
    assert not np.shares_memory(check_matrix(source, 2, name="x"), source)


def test_check_int_accepts_integral_numbers_only() -> None:
    assert check_int(3, name="n") == 3 and check_int(np.int64(4), name="n") == 4
    whole = check_int(2.0, name="n")
    assert whole == 2 and type(whole) is int
    assert check_int(-5, name="n") == -5 and check_int(1, name="n", minimum=1) == 1
    for bad in (True, "3", None, 2.5, np.nan):
        with pytest.raises(TypeError, match=r"^est: n must be an integer, found"):
            check_int(bad, name="n", owner="est")
    with pytest.raises(TypeError, match=r"^n must be an integer, found 2.5$"):
        check_int(2.5, name="n")
    with pytest.raises(ValueError, match=r"^est: n must be >= 1, found 0$"):
        check_int(0, name="n", owner="est", minimum=1)


def test_check_positive_refuses_zero_unless_allowed_and_every_non_number() -> None:
    from lfd_envs.validation import check_positive

    result = check_positive(3, name="dt")
    assert result == 3.0 and type(result) is float
    assert check_positive(0.0, name="dt", allow_zero=True) == 0.0
    for bad in (0.0, -1.0, np.inf, np.nan):
        with pytest.raises(ValueError, match=r"^est: dt must be a finite number > 0, found"):
            check_positive(bad, name="dt", owner="est")
    with pytest.raises(ValueError, match=r"^dt must be a finite number >= 0, found -1$"):
        check_positive(-1, name="dt", allow_zero=True)
    for bad in (True, "1", None, [1.0]):
        with pytest.raises(TypeError, match=r"^est: dt must be a number, found"):
            check_positive(bad, name="dt", owner="est")


def test_check_positive_accepts_every_positive_number_however_small() -> None:
    """Zero is the only bound: numbers in (0, 1) pass unchanged, down to the smallest subnormal.

    A check against the wrong bound (``> 1``, ``>= 1``) would refuse the small time steps
    and gains that these are.
    """
    from lfd_envs.validation import check_positive

    for small in (5e-324, 1e-9, 0.002, 0.5, 1.0 - 2**-53):
        assert check_positive(small, name="dt") == small
        assert check_positive(small, name="dt", allow_zero=True) == small


def test_check_vector_names_the_argument_and_owner_of_non_numbers() -> None:
    """A string or mapping given as a vector is a ``TypeError`` naming ``owner: name``.

    A check that lost either (passing no name or no owner on) would say ``None`` or omit
    the owner.
    """
    for bad in ("fast", {"k": 1.0}):
        with pytest.raises(TypeError, match=r"^JointController: gains must be numbers"):
            check_vector(bad, 3, name="gains", owner="JointController")
    with pytest.raises(TypeError, match=r"^gains must be numbers"):
        check_vector(None, 3, name="gains")


def test_as_float_array_returns_a_float64_array_as_it_is() -> None:
    """No copy of an array that is already float64 (the checks that must copy, copy once).

    Like ``np.asarray``: a large demonstration set passes ``check_trajectories`` as a view
    of the caller's data, not a duplicate; other dtypes give a new float64 array. An
    implementation that always copied would double the memory of every fit.
    """
    from lfd_envs.validation import check_trajectories

    data = np.arange(12.0).reshape(2, 3, 2)
    assert as_float_array(data, name="Y") is data
    assert np.shares_memory(check_trajectories(data, owner="ProMP"), data)
    assert np.shares_memory(check_trajectories(data[..., 0], owner="ProMP"), data)
    single = data.astype(np.float32)
    converted = as_float_array(single, name="Y")
    assert converted.dtype == np.float64 and not np.shares_memory(converted, single)
    np.testing.assert_array_equal(converted, data)


def test_check_trajectories_shapes_counts_and_magnitudes() -> None:
    """Y (n_demos, T, D): every refusal names the estimator and what to change."""
    from lfd_envs.validation import MAX_MAGNITUDE, check_trajectories

    two_d = check_trajectories(np.ones((3, 4)), owner="ProMP")
    assert two_d.shape == (3, 4, 1) and two_d.dtype == np.float64
    assert check_trajectories(np.ones((1, 2, 3)), owner="ProMP").shape == (1, 2, 3)
    assert check_trajectories(np.zeros((0, 2, 1)), owner="ProMP", min_demos=0).shape == (0, 2, 1)
    with pytest.raises(TypeError, match=r"^ProMP.fit: Y must be numbers"):
        check_trajectories("Y", owner="ProMP")
    with pytest.raises(
        ValueError, match=r"^ProMP.fit expects Y of shape \(n_demos, T, D\), found \(5,\)$"
    ):
        check_trajectories(np.ones(5), owner="ProMP")
    with pytest.raises(ValueError, match=r"found \(1, 2, 3, 4\)$"):
        check_trajectories(np.ones((1, 2, 3, 4)), owner="ProMP")
    with pytest.raises(ValueError) as error:
        check_trajectories(np.ones((2, 1, 3)), owner="ProMP")
    assert str(error.value) == (
        "ProMP.fit: Y of shape (2, 1, 3) must hold trajectories of at least 2 samples (T = 1)"
        " of at least one dimension (D = 3)"
    )
    with pytest.raises(ValueError, match=r"\(D = 0\)$"):
        check_trajectories(np.ones((2, 5, 0)), owner="ProMP")
    with pytest.raises(ValueError) as error:
        check_trajectories(np.ones((2, 5, 1)), owner="ProMP", min_demos=3)
    assert str(error.value) == (
        "ProMP needs at least 3 demonstrations, found 2 in Y; record more or lower n_components"
    )
    assert check_trajectories(np.ones((3, 5, 1)), owner="ProMP", min_demos=3).shape == (3, 5, 1)
    with pytest.raises(ValueError, match=r"^ProMP.fit: Y contains NaN or inf$"):
        check_trajectories([[0.0, np.nan]], owner="ProMP")
    edge = np.full((1, 2, 1), MAX_MAGNITUDE)
    assert check_trajectories(-edge, owner="ProMP")[0, 0, 0] == -1e150  # the bound itself is in
    with pytest.raises(ValueError) as error:
        check_trajectories(edge * 10, owner="ProMP")
    assert str(error.value) == (
        "ProMP.fit: Y holds values up to 1e+151; |Y| must stay below 1e+150 (squares of the"
        " values must be finite)"
    )


def test_a_box_needs_one_dimensional_finite_bounds_with_low_below_high() -> None:
    """Every refusal of the constructor, with the owner that ``from_space`` passes on."""
    owner = "lfd/Box-v0"
    shapes = [([0.0, 0.0], [1.0, 1.0, 1.0]), ([[0.0, 0.0]], [[1.0, 1.0]]), ([], [])]
    for low, high in shapes:
        found = f"{np.shape(low)} and {np.shape(high)}"
        with pytest.raises(ValueError) as error:
            ContextBox(low, high, owner)
        assert str(error.value) == (
            f"{owner}: the context box needs 1-D low and high of one shape, found {found}"
        )
    for low, high in (([0.0, 1.0], [1.0, 1.0]), ([0.0], [np.inf]), ([np.nan], [1.0])):
        with pytest.raises(ValueError) as error:
            ContextBox(low, high, owner)
        assert str(error.value) == (
            f"{owner}: the context box needs finite bounds: low {low} must be below high "
            f"{high} in every dimension"
        )
    with pytest.raises(TypeError, match=r"^lfd/Box-v0: low must be numbers"):
        ContextBox("0", [1.0], owner)
    with pytest.raises(TypeError, match=r"^lfd/Box-v0: high must be numbers"):
        ContextBox([0.0], "1", owner)
    with pytest.raises(ValueError, match=r"^context must be finite, found \[nan\] for lfd/Box-v0$"):
        ContextBox([0.0], [1.0], owner).validate([np.nan])


def test_the_space_shortcut_names_its_owner() -> None:
    from gymnasium import spaces

    from lfd_envs.context_box import validate_context

    space = spaces.Box(np.array([0.0, -1.0], np.float32), np.array([1.0, 1.0], np.float32))
    box = ContextBox.from_space(space, "lfd/Box-v0")
    assert box.owner == "lfd/Box-v0" and box.low.dtype == np.float64
    assert validate_context([0.5, 0.0], space, "lfd/Box-v0").tolist() == [0.5, 0.0]
    with pytest.raises(ValueError, match=r"outside the valid range .* for lfd/Box-v0$"):
        validate_context([0.5, 2.0], space, "lfd/Box-v0")
