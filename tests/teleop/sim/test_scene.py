"""The desk scene MJCF (sim_assets/scene.xml, objects.xml) and the object pose helpers of teleop.sim.scene."""

from __future__ import annotations

import os

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco
import numpy as np
import pytest

import sim_assets
from him.depth.camera import KINECT_V1
from him.errors import InvalidInputError
from him.motions import MOTIONS
from teleop.sim.scene import OBJECT_NAMES, PERSON_BODIES, object_names, park_objects, place_object


@pytest.fixture(scope="module")
def scene() -> tuple[mujoco.MjModel, mujoco.MjData]:
    model = mujoco.MjModel.from_xml_path(str(sim_assets.SCENE_XML))
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("rest").id)
    mujoco.mj_forward(model, data)
    return model, data


@pytest.mark.parametrize("path", [sim_assets.SCENE_XML, sim_assets.OBJECTS_XML, sim_assets.HAND_XML])
def test_every_mjcf_file_loads_and_compiles_alone(path) -> None:
    model = mujoco.MjModel.from_xml_path(str(path))
    spec_model = mujoco.MjSpec.from_file(str(path)).compile()
    assert model.nbody == spec_model.nbody > 1
    data = mujoco.MjData(model)
    mujoco.mj_step(model, data)
    assert np.all(np.isfinite(data.qpos))


def test_scene_merges_hand_and_objects_and_keeps_the_hand_settings(scene) -> None:
    model, _ = scene
    hand = mujoco.MjModel.from_xml_path(str(sim_assets.HAND_XML))
    assert model.njnt == hand.njnt == 20
    assert model.nu == hand.nu
    assert model.opt.timestep == pytest.approx(0.002)
    assert model.nmocap == len(OBJECT_NAMES) + len(PERSON_BODIES)
    assert object_names(model) == OBJECT_NAMES
    assert set(OBJECT_NAMES) == {m.object for m in MOTIONS}


def test_render_settings_for_a_kinect_frame(scene) -> None:
    model, _ = scene
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (640, 480)
    assert model.vis.quality.shadowsize == 0
    assert model.nlight >= 1
    assert not np.any(model.light_castshadow)
    near = model.vis.map.znear * model.stat.extent
    far = model.vis.map.zfar * model.stat.extent
    assert near <= 0.4 and far >= 4.0


def test_kinect_camera_matches_kinect_v1_and_sees_the_hand_from_0_6_to_0_9_m(scene) -> None:
    model, data = scene
    cam = model.camera("kinect").id
    assert model.cam_fovy[cam] == pytest.approx(KINECT_V1.fovy_deg, abs=0.01)
    palm = data.site("palm_center").xpos
    rot = data.cam_xmat[cam].reshape(3, 3)
    axis = -rot[:, 2]  # MuJoCo cameras look along their -z
    depth = float(np.dot(palm - data.cam_xpos[cam], axis))
    assert 0.6 <= depth <= 0.9
    # The palm faces the camera: the palm normal (hand frame -z) points back along the optical axis.
    palm_normal = -data.body("hand_root").xmat.reshape(3, 3)[:, 2]
    assert np.dot(palm_normal, axis) < -0.9


def test_desk_top_is_at_z_0_and_the_wall_1_5_to_2_m_behind_the_hand(scene) -> None:
    model, data = scene
    desk = model.geom("desk")
    assert desk.pos[2] + desk.size[2] == pytest.approx(0.0)
    wall = model.geom("wall")
    behind = wall.pos[1] - wall.size[1] - data.site("palm_center").xpos[1]
    assert 1.5 <= behind <= 2.0


# Real-world sizes (metres): bead 12 mm, pen 140 × 9 mm, bulb 45 × 35 mm, lid 50 × 12 mm, ball 30 mm,
# dial 35 × 15 mm, pencil 170 × 7 mm, thread 60 × 1 mm.
@pytest.mark.parametrize(
    ("name", "length", "diameter"),
    [
        ("bead", 0.012, 0.012),
        ("pen", 0.140, 0.009),
        ("bulb", 0.045, 0.035),
        ("lid", 0.012, 0.050),
        ("thread", 0.060, 0.001),
        ("ball", 0.030, 0.030),
        ("dial", 0.015, 0.035),
        ("pencil", 0.170, 0.007),
    ],
)
def test_objects_have_real_world_sizes(scene, name, length, diameter) -> None:
    model, _ = scene
    g = model.geom(name)
    size = g.size
    kind = mujoco.mjtGeom(int(g.type[0]))
    if kind == mujoco.mjtGeom.mjGEOM_SPHERE:
        got = (2 * size[0], 2 * size[0])
    elif kind == mujoco.mjtGeom.mjGEOM_CAPSULE:
        got = (2 * (size[1] + size[0]), 2 * size[0])
    elif kind == mujoco.mjtGeom.mjGEOM_CYLINDER:
        got = (2 * size[1], 2 * size[0])
    else:  # ellipsoid, long axis z
        got = (2 * size[2], 2 * size[0])
    assert got == pytest.approx((length, diameter), abs=5e-4)


def test_nut_is_a_14_mm_hexagon(scene) -> None:
    model, _ = scene
    g = model.geom("nut")
    assert g.type[0] == mujoco.mjtGeom.mjGEOM_MESH
    mesh = model.mesh(int(g.dataid[0]))
    verts = model.mesh_vert[mesh.vertadr[0] : mesh.vertadr[0] + mesh.vertnum[0]]
    assert mesh.vertnum[0] == 12
    # MuJoCo moves a mesh to its inertia frame; sorted extents: thickness, across flats, across corners.
    extents = np.sort(np.ptp(verts, axis=0))
    assert extents == pytest.approx([0.008, 0.014, 0.014 / np.cos(np.pi / 6)], abs=2e-4)


def test_objects_never_collide_with_the_hand(scene) -> None:
    model, _ = scene
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("rest").id)
    object_bodies = {model.body(n).id for n in OBJECT_NAMES}
    object_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] in object_bodies]
    hand_geoms = [g for g in range(model.ngeom) if model.geom_contype[g] or model.geom_conaffinity[g]]
    assert object_geoms and hand_geoms
    for o in object_geoms:
        for h in hand_geoms:
            ct_o, ca_o = model.geom_contype[o], model.geom_conaffinity[o]
            ct_h, ca_h = model.geom_contype[h], model.geom_conaffinity[h]
            assert not (ct_o & ca_h) and not (ct_h & ca_o)
    # Every object through the palm at once: still no contact with an object geom.
    mujoco.mj_forward(model, data)
    palm = data.site("palm_center").xpos.copy()
    for name in OBJECT_NAMES:
        place_object(model, data, name, palm)
    mujoco.mj_forward(model, data)
    touched = {int(c.geom1) for c in data.contact[: data.ncon]} | {
        int(c.geom2) for c in data.contact[: data.ncon]
    }
    assert not touched & set(object_geoms)


def test_place_and_park_objects_by_name() -> None:
    model = mujoco.MjModel.from_xml_path(str(sim_assets.SCENE_XML))
    data = mujoco.MjData(model)
    parked = data.mocap_pos.copy()
    objects = [model.body(n).mocapid[0] for n in OBJECT_NAMES]
    assert np.all(parked[objects, 2] < -0.1)  # under the desk top
    place_object(model, data, "pen", [0.01, -0.05, 0.2], [2.0, 0.0, 0.0, 0.0])
    place_object(model, data, "ball", [0.0, -0.1, 0.25])
    pen = model.body("pen").mocapid[0]
    ball = model.body("ball").mocapid[0]
    assert data.mocap_pos[pen] == pytest.approx([0.01, -0.05, 0.2])
    assert data.mocap_quat[pen] == pytest.approx([1.0, 0.0, 0.0, 0.0])  # normalised
    park_objects(model, data, except_="pen")
    assert data.mocap_pos[pen] == pytest.approx([0.01, -0.05, 0.2])
    assert data.mocap_pos[ball] == pytest.approx(parked[ball])
    park_objects(model, data)
    assert data.mocap_pos == pytest.approx(parked)


def test_unknown_object_names_are_refused_with_the_valid_names() -> None:
    model = mujoco.MjModel.from_xml_path(str(sim_assets.SCENE_XML))
    data = mujoco.MjData(model)
    with pytest.raises(InvalidInputError, match=r"unknown object 'spoon'; expected one of: bead, pen, bulb"):
        place_object(model, data, "spoon", [0, 0, 0])
    with pytest.raises(InvalidInputError, match=r"unknown object 'hand_root'.*pencil"):
        park_objects(model, data, except_=["pen", "hand_root"])
    hand = mujoco.MjModel.from_xml_path(str(sim_assets.HAND_XML))
    with pytest.raises(
        InvalidInputError, match=r"unknown object 'pen'; expected one of: \(none in this model\)"
    ):
        place_object(hand, mujoco.MjData(hand), "pen", [0, 0, 0])


def test_bad_poses_are_refused() -> None:
    model = mujoco.MjModel.from_xml_path(str(sim_assets.SCENE_XML))
    data = mujoco.MjData(model)
    with pytest.raises(InvalidInputError, match=r"pos must be 3 finite numbers"):
        place_object(model, data, "pen", [0, 0])
    with pytest.raises(InvalidInputError, match=r"pos must be 3 finite numbers"):
        place_object(model, data, "pen", [0, np.nan, 0])
    with pytest.raises(InvalidInputError, match=r"quat must be 4 finite numbers"):
        place_object(model, data, "pen", [0, 0, 0], [0, 0, 0, 0])


def test_the_demonstrators_skin_takes_the_subjects_colour() -> None:
    from teleop.sim.hand import HandModel

    rgb = (0.55, 0.38, 0.27)
    m = HandModel(skin_rgb=rgb).model
    for name in ("skin", "person_skin"):
        np.testing.assert_allclose(m.mat_rgba[m.material(name).id][:3], rgb, atol=1e-6)
    face = m.geom("person_head")
    assert m.geom_matid[face.id] == m.material("person_skin").id
