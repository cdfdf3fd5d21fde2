"""A small synthetic OpenSim 4 model exercising what the source models do not.

FreeJoint, BallJoint, UniversalJoint, PinJoint, WeldJoint and CustomJoints with non-unit axes,
constant rotations, PolynomialFunction, MultiplierFunction and NaturalCubicSpline axes; nested
PhysicalOffsetFrames with orientations (in joints, in a body's components and at model level);
a coordinate coupled to a coordinate of another branch that Pinocchio parses later; a locked
coordinate; and a Thelen2003 muscle with fixed, conditional and moving points (NaturalCubicSpline,
MultiplierFunction, PiecewiseLinearFunction), one of them in an offset frame, and a
DeGrooteFregly2016 muscle attached to a nested offset frame.
"""

from __future__ import annotations


def _frame(name, parent, t="0 0 0", o="0 0 0", extra=""):
    return (
        f'<PhysicalOffsetFrame name="{name}"><socket_parent>{parent}</socket_parent>'
        f"<translation>{t}</translation><orientation>{o}</orientation>{extra}"
        "</PhysicalOffsetFrame>"
    )


def _coord(name, lo=-1.0, hi=1.0, default=0.0, locked=False):
    return (
        f'<Coordinate name="{name}"><default_value>{default}</default_value>'
        f"<range>{lo} {hi}</range><locked>{'true' if locked else 'false'}</locked>"
        "</Coordinate>"
    )


def _body(name, mass, com, inertia, components=""):
    comp = f"<components>{components}</components>" if components else ""
    return (
        f'<Body name="{name}"><mass>{mass}</mass><mass_center>{com}</mass_center>'
        f"<inertia>{inertia}</inertia>{comp}</Body>"
    )


def _axis(name, axis, func, coord=""):
    return (
        f'<TransformAxis name="{name}"><coordinates>{coord}</coordinates><axis>{axis}</axis>'
        f"{func}</TransformAxis>"
    )


def _lin(a, b):
    return f'<LinearFunction name="function"><coefficients>{a} {b}</coefficients></LinearFunction>'


def _const(v):
    return f'<Constant name="function"><value>{v}</value></Constant>'


def _std_joint(kind, name, parent, child, coords, frames):
    return (
        f'<{kind} name="{name}"><socket_parent_frame>{parent}</socket_parent_frame>'
        f"<socket_child_frame>{child}</socket_child_frame>"
        f"<coordinates>{coords}</coordinates><frames>{frames}</frames></{kind}>"
    )


def _custom(name, parent, child, coords, frames, axes):
    return (
        f'<CustomJoint name="{name}"><socket_parent_frame>{parent}</socket_parent_frame>'
        f"<socket_child_frame>{child}</socket_child_frame><coordinates>{coords}</coordinates>"
        f"<frames>{frames}</frames><SpatialTransform>{axes}</SpatialTransform></CustomJoint>"
    )


def _point(name, frame, loc):
    return (
        f'<PathPoint name="{name}"><socket_parent_frame>{frame}</socket_parent_frame>'
        f"<location>{loc}</location></PathPoint>"
    )


INERTIA = "0.011 0.013 0.017 0.001 -0.002 0.0015"


def synthetic_osim_text() -> str:
    bodies = "".join(
        [
            _body("b1", 3.0, "0.01 0.1 -0.02", INERTIA),
            _body(
                "b2",
                2.0,
                "0.02 -0.15 0.01",
                INERTIA,
                components=_frame(
                    "b2_site",
                    "..",
                    "0.03 -0.1 0.02",
                    "0.1 0.2 0.3",
                    extra="<components>"
                    + _frame("b2_subsite", "..", "0.01 0 0", "0 0.4 0")
                    + "</components>",
                ),
            ),
            _body("b3", 1.5, "0 -0.1 0", INERTIA),
            _body("b4", 1.0, "0.05 0 0.01", INERTIA),
            _body("b5", 0.8, "0 0.02 0", INERTIA),
            _body("b6", 1.2, "0.01 -0.05 0.02", INERTIA),
            _body("b7", 0.5, "0 -0.03 0", INERTIA),
            _body("b8", 0.7, "0.02 0.01 -0.01", INERTIA),
        ]
    )
    joints = "".join(
        [
            _std_joint(
                "FreeJoint",
                "free",
                "ground_offset",
                "b1_offset",
                "".join(_coord(f"free_{i}", -1.2, 1.2) for i in range(6)),
                _frame("ground_offset", "/ground", "0.1 0.9 -0.2", "0.2 -0.1 0.3")
                + _frame("b1_offset", "/bodyset/b1", "0 0.05 0", "0 0 0.1"),
            ),
            _std_joint(
                "BallJoint",
                "ball",
                "b1_offset",
                "b2_offset",
                "".join(_coord(f"ball_{i}", -1.0, 1.0) for i in range(3)),
                _frame("b1_offset", "/bodyset/b1", "0.02 -0.2 0.01", "-0.3 0.2 0.1")
                + _frame("b2_offset", "/bodyset/b2", "0 0.03 0", "0.1 0 0"),
            ),
            _std_joint(
                "UniversalJoint",
                "universal",
                "/bodyset/b2/b2_site/b2_subsite",
                "/bodyset/b3",
                _coord("uni_x", -1, 1) + _coord("uni_y", -1, 1),
                "",
            ),
            _std_joint(
                "PinJoint",
                "pin",
                "b3_offset",
                "b4_offset",
                _coord("pin_z", -2, 2),
                _frame("b3_offset", "/bodyset/b3", "0 -0.2 0", "0.5 0 0")
                + _frame("b4_offset", "/bodyset/b4", "0.01 0.02 0", "0 0 -0.2"),
            ),
            _std_joint(
                "WeldJoint",
                "weld",
                "b4_offset",
                "/bodyset/b5",
                "",
                _frame("b4_offset", "/bodyset/b4", "0.1 0 0", "0 0.3 0"),
            ),
            _custom(
                "custom",
                "/bodyset/b5",
                "b6_offset",
                _coord("c1", -0.8, 0.9, 0.1)
                + _coord("c2", -1.0, 1.0)
                + _coord("lk", -1, 1, 0.3, locked=True),
                _frame("b6_offset", "/bodyset/b6", "0.01 0.03 -0.02", "0.2 0.1 0"),
                _axis("rotation1", "0 0 2", _lin(-1.0, 0.3), "c2")
                + _axis("rotation2", "1 0 0", _const(0.2))
                + _axis("rotation3", "0 1 0", _lin(1.0, 0.0), "lk")
                + _axis(
                    "translation1",
                    "1 0 0",
                    '<PolynomialFunction name="function"><coefficients>0.3 0.05 0.01'
                    "</coefficients></PolynomialFunction>",
                    "c1",
                )
                + _axis(
                    "translation2",
                    "0 1 0",
                    '<MultiplierFunction name="function"><function>'
                    + _lin(0.02, -0.1)
                    + "</function><scale>1.5</scale></MultiplierFunction>",
                    "c1",
                )
                + _axis("translation3", "0 0 1", _const(0.01)),
            ),
            # b7 hangs from b1; its joint follows coordinate 'dep', coupled to c2 (parsed later)
            _custom(
                "coupled",
                "/bodyset/b1",
                "/bodyset/b7",
                _coord("dep", -3, 3),
                "",
                _axis("rotation1", "0.3 0.4 0.866", _lin(2.0, 0.1), "dep")
                + _axis("rotation2", "1 0 0", _const(0))
                + _axis(
                    "rotation3",
                    "0 1 0",
                    '<NaturalCubicSpline name="function"><x>-3 -1 0 1 3</x>'
                    "<y>-0.2 -0.05 0 0.1 0.3</y></NaturalCubicSpline>",
                    "dep",
                )
                + _axis("translation1", "1 0 0", _lin(0.05, 0.0), "dep")
                + _axis("translation2", "0 1 0", _const(-0.1))
                + _axis("translation3", "0 0 1", _const(0)),
            ),
            _std_joint(
                "PinJoint", "pin2", "/bodyset/b6", "/bodyset/b8", _coord("pin2_z", -2, 2), ""
            ),
        ]
    )
    spline_x = "-1 -0.5 0 0.4 1"
    moving = (
        '<MovingPathPoint name="mp"><socket_parent_frame>/bodyset/b2/b2_site</socket_parent_frame>'
        "<location>0 0 0</location>"
        f'<x_location><NaturalCubicSpline name="x"><x>{spline_x}</x>'
        "<y>0.01 0.02 0.015 0.03 0.02</y></NaturalCubicSpline></x_location>"
        '<y_location><MultiplierFunction name="y"><function>'
        + _lin(0.05, -0.02)
        + "</function><scale>2</scale></MultiplierFunction></y_location>"
        '<z_location><PiecewiseLinearFunction name="z"><x>-1 0 1</x><y>0.0 0.02 0.01</y>'
        "</PiecewiseLinearFunction></z_location>"
        "<socket_x_coordinate>/jointset/ball/ball_1</socket_x_coordinate>"
        "<socket_y_coordinate>/jointset/ball/ball_1</socket_y_coordinate>"
        "<socket_z_coordinate>/jointset/ball/ball_1</socket_z_coordinate>"
        "</MovingPathPoint>"
    )
    conditional = (
        '<ConditionalPathPoint name="cp"><socket_parent_frame>/bodyset/b3</socket_parent_frame>'
        "<location>0.03 -0.05 0.01</location>"
        "<socket_coordinate>/jointset/universal/uni_y</socket_coordinate>"
        "<range>-0.2 0.5</range></ConditionalPathPoint>"
    )
    muscle = (
        '<Thelen2003Muscle name="m1_r"><max_isometric_force>500</max_isometric_force>'
        "<optimal_fiber_length>0.1</optimal_fiber_length>"
        "<tendon_slack_length>0.2</tendon_slack_length>"
        "<pennation_angle_at_optimal>0.1</pennation_angle_at_optimal>"
        '<GeometryPath name="path"><PathPointSet><objects>'
        + _point("origin", "/bodyset/b1", "0.02 0.05 0.01")
        + moving
        + conditional
        + _point("via", "/bodyset/b4", "0.01 0.01 0.02")
        + _point("insertion", "/bodyset/b8", "0.0 -0.04 0.01")
        + "</objects></PathPointSet></GeometryPath></Thelen2003Muscle>"
        '<DeGrooteFregly2016Muscle name="m2"><max_isometric_force>300</max_isometric_force>'
        "<optimal_fiber_length>0.08</optimal_fiber_length>"
        "<tendon_slack_length>0.15</tendon_slack_length>"
        "<pennation_angle_at_optimal>0.05</pennation_angle_at_optimal>"
        '<GeometryPath name="path"><PathPointSet><objects>'
        + _point("o2", "/bodyset/b2/b2_site/b2_subsite", "0.01 0.0 0.02")
        + _point("i2", "/bodyset/b7", "0.0 -0.02 0.01")
        + "</objects></PathPointSet></GeometryPath></DeGrooteFregly2016Muscle>"
    )
    coupler = (
        '<CoordinateCouplerConstraint name="dep_con"><isEnforced>true</isEnforced>'
        "<coupled_coordinates_function>"
        + _lin(0.5, 0.1).replace('name="function"', 'name="f"')
        + "</coupled_coordinates_function><independent_coordinate_names>c2"
        "</independent_coordinate_names><dependent_coordinate_name>dep"
        "</dependent_coordinate_name></CoordinateCouplerConstraint>"
    )
    return (
        '<?xml version="1.0" encoding="UTF-8" ?>\n<OpenSimDocument Version="40000">'
        '<Model name="synthetic"><gravity>0 -9.80665 0</gravity>'
        f'<BodySet name="bodyset"><objects>{bodies}</objects></BodySet>'
        f'<JointSet name="jointset"><objects>{joints}</objects></JointSet>'
        f'<ConstraintSet name="constraintset"><objects>{coupler}</objects></ConstraintSet>'
        f'<ForceSet name="forceset"><objects>{muscle}</objects></ForceSet>'
        "</Model></OpenSimDocument>\n"
    )
