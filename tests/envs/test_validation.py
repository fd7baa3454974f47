"""lfd_envs.validation: strings and bools are not numbers, wherever they hide.

numpy reads ``"0.8"`` as 0.8 and ``True`` as 1.0; the validation refuses both with a
``TypeError`` naming the argument, what it found and where (the value itself, or inside a
list or an array). The other checks of the family are tested in ``test_context_box.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

from lfd_envs.context_box import ContextBox
from lfd_envs.validation import as_float_array, check_matrix, check_trajectories, check_vector

_PREFIX = r"^est: x must be numbers \(an array-like of floats\), found "


@pytest.mark.parametrize(
    ("value", "found"),
    [
        (True, "bool True$"),
        (np.bool_(False), "bool np.False_$"),
        (np.str_("0.5"), "str_ np.str_\\('0.5'\\)$"),
        (np.bytes_(b"1"), "bytes_ np.bytes_\\(b'1'\\)$"),
        (["0.8", "0.0"], "str '0.8' in a list$"),
        ((0.5, True), "bool True in a tuple$"),
        ([[0.5, 1.0], [2.0, b"3"]], "bytes b'3' in a list$"),  # nested: looked into
        (np.array([True, False]), "bool np.True_ in a ndarray$"),
        (np.array(["0.5", "1"]), "str_ np.str_\\('0.5'\\) in a ndarray$"),
        (np.array([1.0, "2"], dtype=object), "str '2' in a ndarray$"),
        (np.array([[1.0, 2.0], [3.0, True]], dtype=object), "bool True in a ndarray$"),
    ],
)
def test_strings_and_bools_are_refused_with_what_and_where(value: object, found: str) -> None:
    with pytest.raises(TypeError, match=_PREFIX + found):
        as_float_array(value, name="x", owner="est")


@pytest.mark.parametrize("check", [check_vector, check_matrix])
def test_vectors_and_matrices_refuse_them_too(check: object) -> None:
    with pytest.raises(TypeError, match=r"^est: x must be numbers .* found bool True in a list"):
        check([1.0, True], 2, name="x", owner="est")  # type: ignore[operator]
    with pytest.raises(TypeError, match=r"^ProMP.fit: Y must be numbers .* found str '1'"):
        check_trajectories([[["1"], ["2"]]], owner="ProMP")


def test_numbers_of_every_kind_still_convert() -> None:
    """Ints, numpy scalars, object arrays of numbers and nested tuples are numbers."""
    mixed = [1, np.float32(0.5), np.int64(2), 3.25]
    assert as_float_array(mixed, name="x").tolist() == [1.0, 0.5, 2.0, 3.25]
    objects = np.array([1, 2.5], dtype=object)
    assert as_float_array(objects, name="x").tolist() == [1.0, 2.5]
    assert as_float_array(((1, 2), (3, 4)), name="x").tolist() == [[1.0, 2.0], [3.0, 4.0]]
    assert as_float_array(np.int64(7), name="x").tolist() == 7.0
    assert as_float_array([], name="x").shape == (0,)
    data = np.arange(6.0).reshape(2, 3)
    assert as_float_array(data, name="x") is data  # arrays of numbers: not looked into, no copy


def test_bools_can_be_allowed_for_masks_but_strings_never() -> None:
    mask = np.array([[True, False], [False, True]])
    assert as_float_array(mask, name="ink", bools=True).tolist() == [[1.0, 0.0], [0.0, 1.0]]
    assert as_float_array([True, 0], name="ink", bools=True).tolist() == [1.0, 0.0]
    with pytest.raises(TypeError, match=r"^ink must be numbers .* found str '1' in a list$"):
        as_float_array([True, "1"], name="ink", bools=True)
    with pytest.raises(TypeError, match=r"^ink must be numbers .* found bytes b'1'$"):
        as_float_array(b"1", name="ink", bools=True)


def test_the_context_box_names_its_owner_when_refusing_them() -> None:
    box = ContextBox([0.0, 0.0], [1.0, 1.0], owner="lfd/Box-v0")
    with pytest.raises(
        TypeError, match=r"^lfd/Box-v0: context must be numbers .* found str '0.8' in a list$"
    ):
        box.validate(["0.8", "0.0"])
    with pytest.raises(TypeError, match=r"^lfd/Box-v0: context must be numbers .* bool True"):
        ContextBox([0.0], [1.0], owner="lfd/Box-v0").validate([True])
    with pytest.raises(TypeError, match=r"^lfd/Box-v0: contexts must be numbers .* bool True"):
        box.validate_many([[0.5, 0.5], [True, 0.5]])
