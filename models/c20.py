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


def build(builder, p):
    """Describe the car with the :class:`models.vehicle.VehicleBuilder`."""
    r0 = builder.wheel_radius                 # axle height: the study's nominal wheel radius
    WheelsetGeometry(axle_box_mass=p.get("axle_box_mass", 0.0))     # refuses a negative mass before any run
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
