"""Rigid transforms: composition, inversion and serialisation (property tests)."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from pointloc.errors import InputError
from pointloc.transforms import Transform, look_at, rotation_from_rotvec, rotvec_from_rotation, is_rotation

finite = st.floats(-3, 3, allow_nan=False, allow_infinity=False)
vec3 = st.tuples(finite, finite, finite).map(np.array)
transforms = st.builds(lambda r, t: Transform.from_rotvec(r, t), vec3, vec3)


@settings(max_examples=60, deadline=None)
@given(transforms, transforms, transforms, vec3)
def test_composition_is_associative_and_matches_sequential_application(a, b, c, p):
    np.testing.assert_allclose((c @ b @ a).apply(p), c.apply(b.apply(a.apply(p))), atol=1e-9)
    assert ((c @ b) @ a).allclose(c @ (b @ a), atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(transforms, vec3)
def test_inverse_round_trip(a, p):
    np.testing.assert_allclose(a.inverse().apply(a.apply(p)), p, atol=1e-9)
    assert (a @ a.inverse()).allclose(Transform.identity(), atol=1e-9)
    np.testing.assert_allclose(Transform.from_matrix(a.as_matrix()).as_matrix(), a.as_matrix())


@settings(max_examples=60, deadline=None)
@given(vec3)
def test_rotvec_round_trip(r):
    R = rotation_from_rotvec(r)
    assert is_rotation(R)
    np.testing.assert_allclose(rotation_from_rotvec(rotvec_from_rotation(R)), R, atol=1e-9)


def test_apply_keeps_shape_and_dict_round_trip():
    T = Transform.from_rotvec([0.1, -0.2, 0.3], [1, 2, 3])
    assert T.apply([0, 0, 0]).shape == (3,)
    np.testing.assert_allclose(T.apply([0, 0, 0]), [1, 2, 3])
    assert T.apply(np.zeros((4, 3))).shape == (4, 3)
    assert Transform.from_dict(T.to_dict()).allclose(T, atol=0)


def test_bad_rotation_is_refused():
    with pytest.raises(InputError, match="rotation"):
        Transform(np.diag([1.0, 1.0, -1.0]), np.zeros(3))
    with pytest.raises(InputError, match="shape"):
        Transform(np.eye(3), np.zeros(3)).apply(np.zeros((2, 2)))


def test_look_at_points_z_at_target_and_y_down():
    cam2world = look_at([0, -1.2, 0], [0, 0, 3])  # camera 1.2 m above the floor (y down world)
    z = cam2world.R[:, 2]
    np.testing.assert_allclose(z, np.array([0, 1.2, 3]) / np.linalg.norm([0, 1.2, 3]))
    assert cam2world.R[1, 1] > 0.9  # image down is roughly world down
    target_cam = cam2world.inverse().apply([0, 0, 3])
    np.testing.assert_allclose(target_cam[:2], 0, atol=1e-12)
