"""Default vehicle: one car of a Bombardier C20-like metro (Stockholm), leading bogie flexible.

The C20's suspension, bogie wheelbase and car inertia are not public (``../shared/reference/vehicle_track.md``);
every value below is an assumption of plausible metro design, chosen so that each wheel carries about 50 kN
(the seed thesis raised the car load until the leading bogie's forces matched those of the train's second car).
Sketch (side view, x forward)::

        car body (mass m_c at height h_c)
    ===========================================
       [ bogie 1 ]  <- 2 b ->  [ bogie 2 ]       secondary: air springs at +/- d_s laterally
      (ws1)   (ws2)           (ws3)   (ws4)      primary: axle-box springs at the journals
"""

from contact.errors import InputError
from models.wheelset_fe import WheelsetGeometry

PARAMETERS = {
    "car_mass": 30600.0,                 # kg: loaded, 8 wheels x ~50 kN with bogies and wheelsets
    "car_inertia": (43000.0, 520000.0, 520000.0),   # kg m^2, box of 14 x 2.8 x 3 m
    "car_height": 1.60,                  # m, centre of mass above top of rail
    "bogie_mass": 3500.0,                # kg, motor bogie frame with motors
    "bogie_inertia": (1800.0, 2500.0, 3500.0),
    "bogie_height": 0.60,
    "bogie_half_distance": 5.25,         # m, bogie centres at +/- from the car centre
    "half_wheelbase": 0.95,              # m
    # N/m per axle box (x, y, z): rubber-chevron-like; the longitudinal 5 MN/m (wheelset yaw stiffness in the
    # bogie 2 k_x (1.14 m)^2 = 13 MN m/rad) gives the thesis' curving behaviour (fig. 4.5: lower friction raises
    # the leading wheelset's and the frame's under-radial yaw); with 15 MN/m the yaw fell with friction
    "primary_stiffness": (5e6, 5e6, 1.0e6, 0.0, 0.0, 0.0),
    "primary_damping": (5e3, 5e3, 10e3, 0.0, 0.0, 0.0),          # N s/m
    "secondary_stiffness": (0.15e6, 0.15e6, 0.40e6, 0.0, 0.0, 0.0),   # per air spring
    "secondary_damping": (150e3, 20e3, 30e3, 0.0, 0.0, 0.0),     # x includes the yaw dampers
    "secondary_half_distance": 1.0,      # m, air springs at +/- laterally
    "secondary_height": 0.90,            # m
    "flexible_leading_bogie": True,
    # kg per axle box, lumped on the wheelset's journals (models.wheelset_fe.WheelsetGeometry.axle_box_mass):
    # 0 as in the seed thesis, which names the omission as an error source (section 5.1)
    "axle_box_mass": 0.0,
}

# The physical range of each number above, (low, high, unit, basis): checked with the [vehicle] overrides when a
# study is built (corrsim.study.study.merge_vehicle_parameters), so a mistyped value (1e308 for 1e8, a lost sign) is
# refused before any run. A list's items share the range; a unit tuple gives each item's unit. None: no bound on
# that side here (the value's own check holds it). The bounds frame every rail vehicle of this layout (a car on
# two two-axle bogies), far outside the C20's own values, not what a metro car may be.
_STIFFNESS_UNITS = ("N/m",) * 3 + ("N m/rad",) * 3
_DAMPING_UNITS = ("N s/m",) * 3 + ("N m s/rad",) * 3
PARAMETER_RANGES = {
    "car_mass": (1e3, 5e5, "kg", "a rail vehicle's car body: 1 t-500 t"),
    "car_inertia": (1e2, 1e8, "kg m^2", "a car body's roll, pitch and yaw: a 1 t, 1 m box to a 500 t, 30 m body "
                                        "(m L^2 / 12 = 4e7 kg m^2)"),
    "car_height": (0.3, 4.0, "m", "the car body's centre of mass above the rail top: above a low floor (0.3 m), "
                                  "below the roof of the loading gauge (about 4 m)"),
    "bogie_mass": (1e2, 5e4, "kg", "a bogie frame with what it carries: 0.1 t (a trolley) to 50 t (a locomotive "
                                   "bogie with its traction motors)"),
    "bogie_inertia": (1.0, 1e6, "kg m^2", "a bogie frame's roll, pitch and yaw: 0.1-50 t over 1-5 m"),
    "bogie_height": (0.1, 2.0, "m", "the bogie frame's centre of mass above the rail top: near the axles "
                                    "(0.3-0.7 m)"),
    "bogie_half_distance": (0.5, 15.0, "m", "half the bogie centres' distance: 2-10 m (19 m bogie centres on a "
                                            "26 m coach)"),
    "half_wheelbase": (0.5, 2.5, "m", "half a bogie's wheelbase: bogies have 1.6-3 m, and the two wheels of 0.8 m "
                                      "diameter must not touch"),
    "primary_stiffness": (0.0, 1e10, _STIFFNESS_UNITS, "an axle-box spring per direction: 0 (none) to 1e10, "
                                                       "a rigid joint; rubber and coil springs are 0.1-50 MN/m"),
    "primary_damping": (0.0, 1e7, _DAMPING_UNITS, "an axle-box damper per direction: 0 (none) to 1e7; "
                                                  "hydraulic dampers are 5-500 kN s/m"),
    "secondary_stiffness": (0.0, 1e10, _STIFFNESS_UNITS, "an air spring per direction: 0 (none) to 1e10, a rigid "
                                                         "joint; air springs are 0.1-1 MN/m"),
    "secondary_damping": (0.0, 1e7, _DAMPING_UNITS, "a secondary damper per direction: 0 (none) to 1e7; hydraulic "
                                                    "and yaw dampers are 5-500 kN s/m"),
    "secondary_half_distance": (0.2, 2.0, "m", "the air springs' lateral half distance: within the car body's half "
                                               "width (1.3-1.7 m)"),
    "secondary_height": (0.1, 3.0, "m", "the air springs above the rail top: between the bogie frame and the car "
                                        "floor (0.5-1.2 m)"),
    "axle_box_mass": (None, 2e3, "kg", "per axle box on the journal: 0 (the seed thesis) to 2 t (an axle-hung "
                                       "motor's share); models.wheelset_fe.WheelsetGeometry refuses below 0 kg"),
}


def build(builder, p):
    """Describe the car with the :class:`models.vehicle.VehicleBuilder`."""
    r0 = builder.wheel_radius                 # axle height: the study's nominal wheel radius
    WheelsetGeometry(axle_box_mass=p.get("axle_box_mass", 0.0))     # refuses a negative mass before any run
    # wheels of radius r0 must not overlap: within a bogie (2 half_wheelbase apart) and between the bogies' inner
    # wheelsets (2 (bogie_half_distance - half_wheelbase) apart)
    a, b = p["half_wheelbase"], p["bogie_half_distance"]
    if not a > r0:
        raise InputError(f"vehicle.half_wheelbase {a} m: the two wheelsets of a bogie, {2 * a:g} m apart, would "
                         f"overlap (wheels of {r0} m radius)")
    if not b - a > r0:
        raise InputError(f"vehicle.half_wheelbase {a} m and vehicle.bogie_half_distance {b} m: the two bogies' "
                         f"inner wheelsets, {2 * (b - a):g} m apart, would overlap (wheels of {r0} m radius)")
    g = 9.81
    air_spring_load = p["car_mass"] * g / 4                              # on the car, upwards
    axle_box_load = -(p["car_mass"] + 2 * p["bogie_mass"]) * g / 8       # on the wheelset, downwards
    builder.body("car", p["car_mass"], p["car_inertia"], (0.0, 0.0, p["car_height"]))
    for k, xb in enumerate((p["bogie_half_distance"], -p["bogie_half_distance"])):
        bogie = f"bogie{k + 1}"
        builder.body(bogie, p["bogie_mass"], p["bogie_inertia"], (xb, 0.0, p["bogie_height"]))
        for side, y in (("left", 1.0), ("right", -1.0)):
            point = (xb, y * p["secondary_half_distance"], p["secondary_height"])
            builder.spring(f"secondary{k + 1}_{side}", bogie, point, "car", point, p["secondary_stiffness"],
                           p["secondary_damping"], preload=(0.0, 0.0, air_spring_load, 0.0, 0.0, 0.0))
        for j, dx in enumerate((p["half_wheelbase"], -p["half_wheelbase"])):
            ws = f"wheelset{2 * k + j + 1}"
            builder.wheelset(ws, xb + dx, flexible=bool(p["flexible_leading_bogie"]) and k == 0)
            for side, y in (("left", 1.0), ("right", -1.0)):
                # the bogie's marker first: the spring acts in its (non-spinning) frame
                builder.spring(f"primary{2 * k + j + 1}_{side}", bogie, (xb + dx, y * 1.14, r0), ws,
                               ("axlebox", side), p["primary_stiffness"], p["primary_damping"],
                               preload=(0.0, 0.0, axle_box_load, 0.0, 0.0, 0.0))
