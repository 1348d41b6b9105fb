# A cluttered table in front of the Panda (wosmanip scene format, see robots/rr_scene.yaml).
#
# The table top of table.yaml (x from 0.3 to 0.9 m, upper surface at z = 0) with boxes and
# cylinders standing on it; every object's centre is half its height above the table.
name: panda_clutter
description: The table of table.yaml with six boxes and cylinders (5-25 cm) standing on it.
obstacles:
  - name: table_top
    type: box
    size: [0.6, 1.2, 0.04]
    position: [0.6, 0.0, -0.02]
  - name: cereal_box            # 8 x 20 x 25 cm, turned 30 degrees about z
    type: box
    size: [0.08, 0.2, 0.25]
    position: [0.7, 0.3, 0.125]
    orientation: [0.0, 0.0, 0.258819, 0.965926]
  - name: small_box             # 6 cm cube
    type: box
    size: [0.06, 0.06, 0.06]
    position: [0.45, 0.1, 0.03]
  - name: shoe_box              # 30 x 18 x 10 cm
    type: box
    size: [0.3, 0.18, 0.1]
    position: [0.72, -0.3, 0.05]
  - name: bottle                # 7 cm diameter, 24 cm high
    type: cylinder
    radius: 0.035
    length: 0.24
    position: [0.55, -0.1, 0.12]
  - name: can                   # 6.6 cm diameter, 12 cm high
    type: cylinder
    radius: 0.033
    length: 0.12
    position: [0.5, 0.28, 0.06]
  - name: pot                   # 20 cm diameter, 14 cm high
    type: cylinder
    radius: 0.1
    length: 0.14
    position: [0.78, 0.02, 0.07]
