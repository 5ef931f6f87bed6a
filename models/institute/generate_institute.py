#!/usr/bin/env python3
"""Generates the bundled institute world: institute.obj, institute.mtl and world.json (see
README.md).

A research institute's floor, the second synthetic building next to the office: a large entrance
hall with pillars, display stands and a cafe on the west; east of it a ring of corridors (the loop)
around a core of two labs, with offices and a meeting room along its north and south sides and a
wing of three labs on its east side. The ring has a wide side (3.2 m, north and west), a normal
side (2.4 m, south and east) and a pinch of 1.2 m beside a riser shaft on the east side; the
hall reaches it through a 4 m opening and a 1.1 m glass door. Every wall segment and piece of
furniture is a closed box, the pillars, table tops and a drum are closed cylinders (boundary
representation). Metres, z up, x east and y north (REP-103). Python 3 standard library only; the
output is byte-identical on every run.

    python3 models/institute/generate_institute.py
"""

import os
import sys

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.dirname(HERE))
import meshgen  # noqa: E402

# heights and thicknesses
WALL_T = 0.12            # interior wall thickness
EXT_T = 0.2              # exterior wall thickness
WALL_H = 2.8             # wall height (no ceiling)
DOOR_H = 2.1             # door opening height, lintel above
WIDE_H = 2.4             # head of the hall's wide opening
POST = 0.05              # metal door frame and glass wall post width
PANE = 1.8               # longest glass pane between two posts

# the plan by inner faces (x east, y north); the interior is x 0 .. 50, y 0 .. 29.2
X_HALL = (0.0, 16.0)     # the hall; its east wall 16.0 .. 16.12 (glass between the rows)
X_WCOR = (16.12, 19.32)  # west corridor of the ring, 3.2 m
X_CORE = (19.44, 39.08)  # the core: lab A (west) and lab B (east)
X_ECOR = (39.2, 41.6)    # east corridor of the ring, 2.4 m
X_WING = (41.72, 50.0)   # the east wing: workshop, arena, server room
Y_SROW = (0.0, 5.0)      # south row of rooms
Y_SCOR = (5.12, 7.52)    # south corridor of the ring, 2.4 m
Y_CORE = (7.64, 20.76)
Y_NCOR = (20.88, 24.08)  # north corridor of the ring, 3.2 m
Y_NROW = (24.2, 29.2)    # north row of rooms
X_MAX, Y_MAX = X_WING[1], Y_NROW[1]

ROW_ROOM = 5.0           # five rooms in each of the north and south rows: 5.0 x 5.0 m clear
DOOR_W = 1.2             # office door
DOOR_U0 = 1.0            # an office door spans u = 1.0 .. 2.2 (room coordinates, unmirrored)
LAB_A_SPLIT = 29.2       # the partition between lab A and lab B: x 29.2 .. 29.32
WING_SPLITS = (9.6, 19.5)  # wing partitions: y 9.6 .. 9.72 and 19.5 .. 19.62

# openings (clear ranges along their wall)
HALL_DOOR = (5.77, 6.87)     # narrow glass door hall - ring, 1.1 m, on the south corridor's axis
HALL_OPENING = (15.0, 19.0)  # wide opening hall - west corridor, 4.0 m
LAB_A_DOOR = (23.0, 24.6)    # lab A's double door on the north corridor, 1.6 m
LAB_B_DOOR = (33.9, 35.1)    # lab B's door on the south corridor, 1.2 m
LAB_LINK_DOOR = (13.4, 14.6)  # the door between lab A and lab B, 1.2 m
WORKSHOP_DOOR = (8.0, 9.2)   # wing doors on the east corridor: 1.2, 1.6 and 1.0 m
ARENA_DOOR = (15.0, 16.6)
SERVER_DOOR = (21.8, 22.8)
RISER = (39.2, 40.4, 10.6, 13.6)  # the riser shaft in the east corridor; the pinch beside it 1.2 m

# name: diffuse colour, opacity, specular, sonar reflection (paper 3.4, degrees)
MATERIALS = {
    "plaster": ((0.90, 0.88, 0.83), 1.0, 0.05, (20.0, 35.0, -2.5, 12.0)),
    "glass": ((0.68, 0.80, 0.86), 0.35, 0.60, (8.0, 15.0, -1.0, 6.0)),
    "concrete": ((0.70, 0.70, 0.68), 1.0, 0.08, (16.0, 28.0, -2.0, 10.0)),
    "wood": ((0.55, 0.36, 0.20), 1.0, 0.15, (25.0, 45.0, -3.0, 18.0)),
    "metal": ((0.50, 0.56, 0.64), 1.0, 0.50, (10.0, 18.0, -1.2, 8.0)),
    "floor": ((0.64, 0.63, 0.60), 1.0, 0.05, (28.0, 55.0, -3.5, 22.0)),
}

# furniture of a row room in room coordinates: u along +x from the room's west face, w into the
# room from the corridor wall's room-side face; the door spans u = 1.0 .. 2.2, the centre is
# (2.5, 2.5) (name, material, u0, u1, w0, w1, z0, z1)
SEAT, BACK_TOP = 0.45, 0.95
OFFICE_LAYOUT = [
    ("desk_%sa", "wood", 3.00, 4.60, 4.10, 4.90, 0.0, 0.75),
    ("chair_%sa", "wood", 3.55, 4.05, 3.40, 3.90, 0.0, SEAT),
    ("chair_back_%sa", "wood", 3.55, 4.05, 3.40, 3.48, SEAT, BACK_TOP),
    ("desk_%sb", "wood", 0.10, 0.90, 2.80, 4.40, 0.0, 0.75),
    ("chair_%sb", "wood", 1.05, 1.55, 3.30, 3.80, 0.0, SEAT),
    ("chair_back_%sb", "wood", 1.47, 1.55, 3.30, 3.80, SEAT, BACK_TOP),
    ("cabinet_%s", "metal", 4.30, 4.90, 0.10, 0.90, 0.0, 1.0),
    ("shelf_%sa", "metal", 0.10, 0.50, 0.90, 2.30, 0.0, 1.9),
    ("shelf_%sb", "metal", 4.50, 4.90, 1.80, 3.40, 0.0, 1.9),
]
MEETING_LAYOUT = [
    ("table_%s", "wood", 1.50, 3.50, 3.30, 4.30, 0.0, 0.72),
    ("chair_%sa", "wood", 1.80, 2.25, 4.40, 4.85, 0.0, SEAT),
    ("chair_back_%sa", "wood", 1.80, 2.25, 4.77, 4.85, SEAT, BACK_TOP),
    ("chair_%sb", "wood", 2.75, 3.20, 4.40, 4.85, 0.0, SEAT),
    ("chair_back_%sb", "wood", 2.75, 3.20, 4.77, 4.85, SEAT, BACK_TOP),
    ("chair_%sc", "wood", 0.95, 1.40, 3.55, 4.00, 0.0, SEAT),
    ("chair_back_%sc", "wood", 0.95, 1.03, 3.55, 4.00, SEAT, BACK_TOP),
    ("chair_%sd", "wood", 3.60, 4.05, 3.55, 4.00, 0.0, SEAT),
    ("chair_back_%sd", "wood", 3.97, 4.05, 3.55, 4.00, SEAT, BACK_TOP),
    ("cabinet_%s", "metal", 4.30, 4.90, 0.10, 0.90, 0.0, 1.0),
]
KITCHEN_LAYOUT = [
    ("counter_%s", "wood", 0.10, 3.90, 4.35, 4.95, 0.0, 0.9),
    ("fridge_%s", "metal", 4.20, 4.90, 4.25, 4.95, 0.0, 1.8),
    ("table_%s", "wood", 3.40, 4.40, 1.60, 2.60, 0.0, 0.75),
    ("chair_%sa", "wood", 3.60, 4.05, 1.05, 1.50, 0.0, SEAT),
    ("chair_back_%sa", "wood", 3.60, 4.05, 1.05, 1.13, SEAT, BACK_TOP),
    ("chair_%sb", "wood", 3.60, 4.05, 2.70, 3.15, 0.0, SEAT),
    ("chair_back_%sb", "wood", 3.60, 4.05, 3.07, 3.15, SEAT, BACK_TOP),
    ("copier_%s", "metal", 0.10, 0.80, 1.60, 2.40, 0.0, 1.2),
]
# the rows, west to east: (name, kind); kind "meeting" gets a glass corridor wall
NORTH_ROW = [("n1", "office"), ("n2", "office"), ("n3", "meeting"), ("n4", "office"), ("n5", "office")]
SOUTH_ROW = [("s1", "office"), ("s2", "office"), ("s3", "office"), ("s4", "kitchen"), ("s5", "office")]
LAYOUTS = {"office": OFFICE_LAYOUT, "meeting": MEETING_LAYOUT, "kitchen": KITCHEN_LAYOUT}

# the hall: concrete pillars on a 4 x 6 m grid (radius 0.3), the rest in world coordinates
PILLAR_X = (4.0, 8.0, 12.0)
PILLAR_Y = (5.5, 11.5, 17.5, 23.5)
PILLAR_R = 0.3
VITRINES = [("a", 6.0, 8.5), ("b", 10.0, 8.5), ("c", 6.0, 2.5), ("d", 10.0, 2.5)]  # 0.8 m square
CAFE_TABLES = [("a", 6.5, 26.4), ("b", 10.0, 26.4), ("c", 13.5, 26.4)]  # round, radius 0.4
HALL_FURNITURE = [
    ("table_exhibit_hall", "wood", 12.40, 14.60, 1.40, 2.60, 0.0, 0.75),
    ("panel_display_hall_a", "wood", 5.00, 7.00, 20.46, 20.54, 0.0, 1.8),
    ("panel_display_hall_b", "wood", 9.00, 11.00, 20.46, 20.54, 0.0, 1.8),
    ("desk_reception", "wood", 0.80, 2.40, 18.00, 18.70, 0.0, 1.05),
    ("desk_reception_return", "wood", 0.80, 1.40, 18.70, 19.80, 0.0, 1.05),
    ("chair_reception", "wood", 1.70, 2.15, 18.95, 19.40, 0.0, SEAT),
    ("chair_back_reception", "wood", 1.70, 2.15, 19.32, 19.40, SEAT, BACK_TOP),
    ("cabinet_reception", "metal", 0.10, 0.60, 20.30, 21.90, 0.0, 1.9),
    ("bench_hall_south", "wood", 0.30, 0.80, 3.00, 6.00, 0.0, SEAT),
    ("bench_hall_north", "wood", 0.30, 0.80, 24.00, 27.00, 0.0, SEAT),
    ("sofa_hall", "wood", 0.30, 1.10, 0.30, 2.30, 0.0, SEAT),
    ("sofa_back_hall", "wood", 0.30, 0.50, 0.30, 2.30, SEAT, 0.85),
    ("table_coffee_hall", "wood", 1.60, 2.40, 0.90, 1.70, 0.0, SEAT),
    ("counter_cafe", "wood", 2.00, 6.00, 28.50, 29.15, 0.0, 1.0),
]
# two things along the north corridor's north wall; 2.75 m of it stay clear
NORTH_CORRIDOR_FURNITURE = [
    ("bench_corridor_north", "wood", 30.00, 31.60, 23.63, 24.05, 0.0, SEAT),
    ("bin_corridor_north", "metal", 32.20, 33.20, 23.68, 24.05, 0.0, 1.0),
]

# labs, world coordinates (name, material, x0, x1, y0, y1, z0, z1)
LAB_A_FURNITURE = [  # robot lab: a wall bench, an island, racks, a test table, a desk
    ("bench_lab_a_wall", "wood", 19.54, 20.34, 8.00, 19.00, 0.0, 0.9),
    ("bench_lab_a_island", "wood", 22.00, 26.00, 9.20, 10.20, 0.0, 0.9),
    ("rack_lab_a_south", "metal", 28.60, 29.15, 8.00, 11.00, 0.0, 1.9),
    ("rack_lab_a_north", "metal", 28.60, 29.15, 16.50, 19.50, 0.0, 1.9),
    ("table_lab_a", "wood", 26.40, 27.80, 7.90, 9.30, 0.0, 0.75),
    ("cabinet_lab_a", "metal", 20.50, 21.70, 20.10, 20.70, 0.0, 1.0),
    ("desk_lab_a", "wood", 25.60, 27.20, 19.90, 20.70, 0.0, 0.75),
    ("chair_lab_a", "wood", 26.15, 26.60, 19.30, 19.75, 0.0, SEAT),
    ("chair_back_lab_a", "wood", 26.15, 26.60, 19.30, 19.38, SEAT, BACK_TOP),
]
# electronics lab: open floor inside the door, then three rows of benches either side of a 2.6 m
# aisle
LAB_B_FURNITURE = [
    ("bench_lab_b_1w", "wood", 30.20, 33.20, 12.00, 12.80, 0.0, 0.9),
    ("bench_lab_b_1e", "wood", 35.80, 38.60, 12.00, 12.80, 0.0, 0.9),
    ("bench_lab_b_2w", "wood", 30.20, 33.20, 15.20, 16.00, 0.0, 0.9),
    ("bench_lab_b_2e", "wood", 35.80, 38.60, 15.20, 16.00, 0.0, 0.9),
    ("bench_lab_b_3w", "wood", 30.20, 33.20, 18.20, 19.00, 0.0, 0.9),
    ("bench_lab_b_3e", "wood", 35.80, 38.60, 18.20, 19.00, 0.0, 0.9),
    ("chair_lab_b_a", "wood", 30.80, 31.25, 11.40, 11.85, 0.0, SEAT),
    ("chair_lab_b_b", "wood", 31.90, 32.35, 11.40, 11.85, 0.0, SEAT),
    ("chair_lab_b_c", "wood", 36.60, 37.05, 11.40, 11.85, 0.0, SEAT),
    ("chair_lab_b_d", "wood", 37.70, 38.15, 11.40, 11.85, 0.0, SEAT),
    ("shelf_lab_b", "metal", 38.50, 39.00, 8.20, 10.20, 0.0, 1.9),
    ("cabinet_lab_b", "metal", 29.60, 31.60, 7.70, 8.30, 0.0, 1.0),
]
WORKSHOP_FURNITURE = [
    ("bench_workshop", "wood", 49.20, 49.90, 1.00, 8.00, 0.0, 0.9),
    ("lathe_workshop", "metal", 44.00, 46.00, 0.30, 1.10, 0.0, 1.2),
    ("drill_workshop", "metal", 47.00, 47.80, 0.30, 1.00, 0.0, 1.6),
    ("shelf_workshop", "metal", 41.82, 42.32, 0.50, 3.50, 0.0, 1.9),
    ("table_workshop", "wood", 44.50, 46.50, 3.00, 4.00, 0.0, 0.9),
    ("cabinet_workshop", "metal", 46.50, 48.50, 8.90, 9.50, 0.0, 1.0),
]
ARENA_FURNITURE = [  # a test arena: open floor, a few obstacles, a charging dock
    ("crate_arena_a", "wood", 44.00, 44.80, 11.00, 11.80, 0.0, 0.6),
    ("crate_arena_b", "wood", 47.50, 48.30, 17.00, 17.80, 0.0, 0.6),
    ("dock_arena", "metal", 49.50, 49.90, 14.50, 15.50, 0.0, 0.5),
    ("shelf_arena", "metal", 43.00, 46.00, 18.90, 19.40, 0.0, 1.9),
]
ARENA_DRUM = (48.0, 12.0, 0.3, 0.9)  # x, y, radius, height (metal)
SERVER_FURNITURE = [
    ("rack_server_a", "metal", 44.00, 49.00, 24.00, 25.00, 0.0, 2.0),
    ("rack_server_b", "metal", 44.00, 49.00, 26.60, 27.60, 0.0, 2.0),
    ("desk_server", "wood", 41.82, 42.62, 25.00, 26.60, 0.0, 0.75),
    ("chair_server", "wood", 42.80, 43.25, 25.55, 26.00, 0.0, SEAT),
    ("chair_back_server", "wood", 43.17, 43.25, 25.55, 26.00, SEAT, BACK_TOP),
    ("ups_server", "metal", 49.20, 49.90, 20.00, 21.20, 0.0, 1.5),
]


def row_rooms():
    """The north and south row rooms: name, kind, side, clear x range, door, centre."""
    out = []
    for side, row in (("north", NORTH_ROW), ("south", SOUTH_ROW)):
        sign = 1.0 if side == "north" else -1.0
        face = Y_NROW[0] if side == "north" else Y_SROW[1]   # corridor wall, room side
        wall_c = face - sign * WALL_T / 2                       # its centre line
        for k, (name, kind) in enumerate(row):
            x0 = X_WCOR[0] + k * (ROW_ROOM + WALL_T)
            mirrored = k % 2 == 1  # odd rooms have the door at their east end
            door_u = ROW_ROOM - DOOR_U0 - DOOR_W / 2 if mirrored else DOOR_U0 + DOOR_W / 2
            out.append({
                "name": name, "kind": kind, "side": side, "sign": sign, "index": k,
                "x0": x0, "x1": x0 + ROW_ROOM, "face": face, "mirrored": mirrored,
                "door_x0": x0 + door_u - DOOR_W / 2, "door_x1": x0 + door_u + DOOR_W / 2,
                "door": (x0 + door_u, wall_c),
                "centre": (x0 + ROW_ROOM / 2, face + sign * ROW_ROOM / 2),
            })
    return out


def rooms():
    """Every room a mission can visit: name, kind, door (centre of the opening on its wall's
    centre line), centre (a free point inside, the goal), the door's clear width and the axis its
    wall runs along."""
    out = [{"name": r["name"], "kind": r["kind"], "door": r["door"], "centre": r["centre"],
            "door_width": DOOR_W, "wall": "x"} for r in row_rooms()]
    mid = lambda r: (r[0] + r[1]) / 2  # noqa: E731
    out += [
        {"name": "lab_a", "kind": "lab", "door": (mid(LAB_A_DOOR), Y_CORE[1] + WALL_T / 2),
         "centre": (24.4, 14.0), "door_width": LAB_A_DOOR[1] - LAB_A_DOOR[0], "wall": "x"},
        {"name": "lab_b", "kind": "lab", "door": (mid(LAB_B_DOOR), Y_CORE[0] - WALL_T / 2),
         "centre": (34.5, 9.8), "door_width": LAB_B_DOOR[1] - LAB_B_DOOR[0], "wall": "x"},
        {"name": "workshop", "kind": "lab", "door": (X_WING[0] - WALL_T / 2, mid(WORKSHOP_DOOR)),
         "centre": (45.5, 6.0), "door_width": WORKSHOP_DOOR[1] - WORKSHOP_DOOR[0], "wall": "y"},
        {"name": "arena", "kind": "lab", "door": (X_WING[0] - WALL_T / 2, mid(ARENA_DOOR)),
         "centre": (46.0, 14.0), "door_width": ARENA_DOOR[1] - ARENA_DOOR[0], "wall": "y"},
        {"name": "server", "kind": "lab", "door": (X_WING[0] - WALL_T / 2, mid(SERVER_DOOR)),
         "centre": (45.0, 22.2), "door_width": SERVER_DOOR[1] - SERVER_DOOR[0], "wall": "y"},
    ]
    return out


def span_box(mesh, name, material, axis, a0, a1, c0, c1, z0, z1):
    """A box from a0 to a1 along `axis` ("x" or "y") and c0 .. c1 across it."""
    if axis == "x":
        mesh.box(name, material, a0, a1, c0, c1, z0, z1)
    else:
        mesh.box(name, material, c0, c1, a0, a1, z0, z1)


def wall(mesh, name, axis, a0, a1, c0, c1, doors=()):
    """A plaster wall along `axis` from a0 to a1 with door openings [(door name, b0, b1)], each
    with a lintel from DOOR_H up; the segments are named wall_<name>_1, _2, .."""
    edges = [a0]
    for _, b0, b1 in doors:
        edges += [b0, b1]
    edges.append(a1)
    for i in range(0, len(edges), 2):
        span_box(mesh, "wall_%s_%d" % (name, i // 2 + 1), "plaster", axis, edges[i], edges[i + 1],
                 c0, c1, 0.0, WALL_H)
    for door, b0, b1 in doors:
        span_box(mesh, "lintel_%s" % door, "plaster", axis, b0, b1, c0, c1, DOOR_H, WALL_H)


def glass_run(mesh, name, axis, a0, a1, c0, c1, first):
    """Glass panes from a0 to a1 with metal posts between them, none longer than PANE; returns
    the next pane number."""
    n = max(1, int(-(-(a1 - a0 - 1e-9) // PANE)))
    pane = (a1 - a0 - (n - 1) * POST) / n
    a = a0
    for i in range(n):
        span_box(mesh, "glass_%s_%d" % (name, first + i), "glass", axis, a, a + pane, c0, c1, 0.0, WALL_H)
        a += pane
        if i < n - 1:
            span_box(mesh, "post_%s_%d" % (name, first + i), "metal", axis, a, a + POST, c0, c1, 0.0, WALL_H)
            a += POST
    return first + n


def glass_wall(mesh, name, axis, a0, a1, c0, c1, doors=()):
    """A glass wall along `axis` with openings [(door name, b0, b1, head)] in metal frames (posts
    outside the clear range b0 .. b1, a head at `head`, glass above it)."""
    a, number = a0, 1
    for door, b0, b1, head in doors:
        number = glass_run(mesh, name, axis, a, b0 - POST, c0, c1, number)
        span_box(mesh, "doorframe_%s_1" % door, "metal", axis, b0 - POST, b0, c0, c1, 0.0, WALL_H)
        span_box(mesh, "doorframe_%s_head" % door, "metal", axis, b0, b1, c0, c1, head, head + POST)
        span_box(mesh, "glass_lintel_%s" % door, "glass", axis, b0, b1, c0, c1, head + POST, WALL_H)
        span_box(mesh, "doorframe_%s_2" % door, "metal", axis, b1, b1 + POST, c0, c1, 0.0, WALL_H)
        a = b1 + POST
    glass_run(mesh, name, axis, a, a1, c0, c1, number)


def room_box(mesh, room, name, material, u0, u1, w0, w1, z0, z1):
    """A box given in row-room coordinates (mirrored in u for odd rooms, in y for the south row)."""
    if room["mirrored"]:
        u0, u1 = ROW_ROOM - u1, ROW_ROOM - u0
    y0, y1 = sorted((room["face"] + room["sign"] * w0, room["face"] + room["sign"] * w1))
    mesh.box(name, material, room["x0"] + u0, room["x0"] + u1, y0, y1, z0, z1)


def row(mesh, side):
    """One row of rooms: its corridor wall with doors (glass for the meeting room), the
    partitions between the rooms and their furniture."""
    rs = [r for r in row_rooms() if r["side"] == side]
    c0, c1 = sorted((rs[0]["face"], rs[0]["face"] - rs[0]["sign"] * WALL_T))
    far = Y_NROW[1] if side == "north" else Y_SROW[0]
    for r in rs:
        # the corridor wall in front of the room, from the partition west of it to its east face
        a0 = X_WCOR[0] if r["index"] == 0 else r["x0"] - WALL_T
        a1 = X_ECOR[1] if r["index"] == len(rs) - 1 else r["x1"]
        door = (r["name"], r["door_x0"], r["door_x1"])
        if r["kind"] == "meeting":
            wall(mesh, "corridor_%s_west" % r["name"], "x", a0, r["x0"], c0, c1)
            glass_wall(mesh, "corridor_%s" % r["name"], "x", r["x0"], r["x1"], c0, c1,
                       [door + (DOOR_H,)])
        else:
            wall(mesh, "corridor_%s" % r["name"], "x", a0, a1, c0, c1, [door])
        if r["index"] > 0:
            y0, y1 = sorted((r["face"], far))
            mesh.box("wall_partition_%s" % r["name"], "plaster", r["x0"] - WALL_T, r["x0"], y0, y1,
                     0.0, WALL_H)
        for name, material, u0, u1, w0, w1, z0, z1 in LAYOUTS[r["kind"]]:
            room_box(mesh, r, name % r["name"], material, u0, u1, w0, w1, z0, z1)


def boxes(mesh, table):
    for name, material, x0, x1, y0, y1, z0, z1 in table:
        mesh.box(name, material, x0, x1, y0, y1, z0, z1)


def hall(mesh):
    """Pillars, display stands (a metal plinth under a glass case), cafe tables with two chairs
    each, the reception, benches, a sofa corner and the cafe counter."""
    for i, y in enumerate(PILLAR_Y):
        for j, x in enumerate(PILLAR_X):
            mesh.cylinder("pillar_hall_%d%d" % (i + 1, j + 1), "concrete", (x, y, 0.0), (0.0, 0.0, 1.0),
                          WALL_H, PILLAR_R, 16)
    for tag, x, y in VITRINES:
        mesh.box("plinth_vitrine_%s" % tag, "metal", x - 0.4, x + 0.4, y - 0.4, y + 0.4, 0.0, 0.9)
        mesh.box("case_vitrine_%s" % tag, "glass", x - 0.4, x + 0.4, y - 0.4, y + 0.4, 0.9, 1.7)
    for tag, x, y in CAFE_TABLES:
        mesh.cylinder("stand_cafe_%s" % tag, "metal", (x, y, 0.0), (0.0, 0.0, 1.0), 0.72, 0.06, 8)
        mesh.cylinder("table_cafe_%s" % tag, "wood", (x, y, 0.72), (0.0, 0.0, 1.0), 0.03, 0.4, 16)
        for k, dx in (("w", -0.775), ("e", 0.775)):
            mesh.box("chair_cafe_%s%s" % (tag, k), "wood", x + dx - 0.225, x + dx + 0.225,
                     y - 0.225, y + 0.225, 0.0, SEAT)
    boxes(mesh, HALL_FURNITURE)


def build():
    mesh = meshgen.Mesh()
    mesh.box("floor_slab", "floor", -EXT_T, X_MAX + EXT_T, -EXT_T, Y_MAX + EXT_T, -0.05, 0.0)

    # exterior: the north and south walls run the whole length, the end walls fit between them;
    # the hall's west facade is glass between metal posts
    mesh.box("wall_exterior_south", "plaster", -EXT_T, X_MAX + EXT_T, -EXT_T, 0.0, 0.0, WALL_H)
    mesh.box("wall_exterior_north", "plaster", -EXT_T, X_MAX + EXT_T, Y_MAX, Y_MAX + EXT_T, 0.0, WALL_H)
    mesh.box("wall_exterior_east", "plaster", X_MAX, X_MAX + EXT_T, 0.0, Y_MAX, 0.0, WALL_H)
    glass_wall(mesh, "facade_west", "y", 0.0, Y_MAX, -EXT_T, 0.0)

    # the hall's east wall: plaster beside the rows, glass along the west corridor with the
    # narrow door and the wide opening
    hx0, hx1 = X_HALL[1], X_WCOR[0]
    mesh.box("wall_hall_east_south", "plaster", hx0, hx1, 0.0, Y_SCOR[0], 0.0, WALL_H)
    glass_wall(mesh, "hall_east", "y", Y_SCOR[0], Y_NCOR[1], hx0, hx1,
               [("hall_door",) + HALL_DOOR + (DOOR_H,), ("hall_opening",) + HALL_OPENING + (WIDE_H,)])
    mesh.box("wall_hall_east_north", "plaster", hx0, hx1, Y_NCOR[1], Y_MAX, 0.0, WALL_H)

    # the rows of rooms north and south of the ring
    row(mesh, "north")
    row(mesh, "south")

    # the core: north and south walls run its whole length, west, east and the lab partition (with
    # the door between the labs) fit between them
    cx0, cx1 = X_WCOR[1], X_ECOR[0]
    wall(mesh, "core_north", "x", cx0, cx1, Y_CORE[1], Y_NCOR[0], [("lab_a",) + LAB_A_DOOR])
    wall(mesh, "core_south", "x", cx0, cx1, Y_SCOR[1], Y_CORE[0], [("lab_b",) + LAB_B_DOOR])
    mesh.box("wall_core_west", "plaster", cx0, X_CORE[0], Y_CORE[0], Y_CORE[1], 0.0, WALL_H)
    mesh.box("wall_core_east", "plaster", X_CORE[1], cx1, Y_CORE[0], Y_CORE[1], 0.0, WALL_H)
    wall(mesh, "partition_lab_a_lab_b", "y", Y_CORE[0], Y_CORE[1], LAB_A_SPLIT, LAB_A_SPLIT + WALL_T,
         [("lab_a_lab_b",) + LAB_LINK_DOOR])
    rx0, rx1, ry0, ry1 = RISER
    mesh.box("riser_east_corridor", "concrete", rx0, rx1, ry0, ry1, 0.0, WALL_H)

    # the east wing: its corridor wall with three doors, two partitions
    wall(mesh, "wing_west", "y", 0.0, Y_MAX, X_ECOR[1], X_WING[0],
         [("workshop",) + WORKSHOP_DOOR, ("arena",) + ARENA_DOOR, ("server",) + SERVER_DOOR])
    for name, y in (("workshop_arena", WING_SPLITS[0]), ("arena_server", WING_SPLITS[1])):
        mesh.box("wall_partition_%s" % name, "plaster", X_WING[0], X_MAX, y, y + WALL_T, 0.0, WALL_H)

    # furniture
    hall(mesh)
    boxes(mesh, NORTH_CORRIDOR_FURNITURE)
    boxes(mesh, LAB_A_FURNITURE)
    boxes(mesh, LAB_B_FURNITURE)
    boxes(mesh, WORKSHOP_FURNITURE)
    boxes(mesh, ARENA_FURNITURE)
    dx, dy, dr, dh = ARENA_DRUM
    mesh.cylinder("drum_arena", "metal", (dx, dy, 0.0), (0.0, 0.0, 1.0), dh, dr, 16)
    boxes(mesh, SERVER_FURNITURE)
    return mesh


def manifest():
    materials = {}
    for name, (kd, opacity, _, (beta, theta0, slope, theta_min)) in MATERIALS.items():
        materials[name] = {
            "color": list(kd),
            "opacity": opacity,
            "sonar": {"beta_deg": beta, "theta0_deg": theta0, "theta_slope_deg_per_m": slope,
                      "theta_min_deg": theta_min},
        }
    ny = (Y_NCOR[0] + Y_NCOR[1]) / 2
    ex = (X_ECOR[0] + X_ECOR[1]) / 2
    return {
        "name": "institute",
        "mesh": "institute.obj",
        "up": "z",
        "scale": 1.0,
        "robot": "../b21/b21.json",
        "default_material": "plaster",
        "materials": materials,
        "grid": {"cell_size": 0.05, "z_min": 0.05, "z_max": 1.5},
        "cameras": {
            # high in the hall's south-east corner by the glass door, over the pillars to the
            # entrance and the reception
            "hall": {"position": [15.5, 0.5, 4.5], "look_at": [5.0, 17.0, 0.0], "fov_deg": 60},
            # high at the north corridor's west end, down its length
            "ring_north": {"position": [17.0, ny, 2.5], "look_at": [38.0, ny, 0.3], "fov_deg": 60},
            # at the east corridor's south end, north through the pinch at the riser
            "ring_east": {"position": [ex + 0.4, Y_SCOR[0] + 0.3, 2.5], "look_at": [ex, 22.0, 0.3],
                          "fov_deg": 60},
            # high and oblique from the south, the whole floor in view
            "overview": {"position": [X_MAX / 2, -17.0, 33.0], "look_at": [X_MAX / 2, Y_MAX / 2, 0.0],
                         "fov_deg": 60},
        },
        "start": {"x": 2.0, "y": 14.5, "theta": 0.0},
    }


def main():
    mesh = build()
    header = ["PSS institute world, generated by generate_institute.py; do not edit by hand.",
              "metres, z up, x east, y north; every object a closed box or cylinder; %d triangles"
              % mesh.triangle_count()]
    mesh.write_obj(os.path.join(HERE, "institute.obj"), "institute.mtl", header)
    meshgen.write_mtl(os.path.join(HERE, "institute.mtl"),
                      [(name, kd, opacity, ks) for name, (kd, opacity, ks, _) in MATERIALS.items()],
                      header[:1])
    meshgen.write_json(os.path.join(HERE, "world.json"), manifest())
    print("institute: %d objects, %d triangles" % (len(mesh.solids), mesh.triangle_count()))


if __name__ == "__main__":
    main()
