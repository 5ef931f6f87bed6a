#!/usr/bin/env python3
"""Checks the bundled models; exits non-zero on the first failed check list.

    python3 models/check_models.py [--map]

- the generators reproduce the committed outputs byte for byte (and so are deterministic);
- every OBJ face index is valid, every object is a closed, consistently outward-wound solid;
- office: the corridor band and every door opening are free, no furniture comes within 0.6 m of
  the line from a door to its office's centre, the start pose and the cameras are sensible, the
  manifest's colours equal the .mtl's;
- institute: the same for its rooms and labs, plus: the four corridors of the ring are free and
  it is a loop, the narrow passages are 1.0 .. 1.3 m and the wide ones at least 3 m, glass and at
  least one other sonar behaviour are used, and on a 0.1 m grid with obstacles grown by the B21's
  radius every room, the mission institute-rounds.json and the whole ring are reachable from the
  start pose;
- b21: height and radius, laser boxes around the laser poses, transducers on the sonar ring.
--map prints the worlds' top-view occupancy at 0.25 m for the obstacle band of the manifest.
Python 3 standard library only.
"""

import json
import math
import os
import subprocess
import sys

sys.dont_write_bytecode = True
MODELS = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(MODELS, "office"))
sys.path.insert(0, os.path.join(MODELS, "institute"))
import generate_office  # noqa: E402
import generate_institute  # noqa: E402

FURNITURE = ("desk_", "chair_", "table_", "cabinet_", "shelf_", "counter_", "fridge_", "sofa_")
# the institute's furniture besides these: everything that is no wall, lintel, glass wall, post,
# door frame, riser or pillar
STRUCTURE = ("floor_", "wall_", "lintel_", "glass_", "post_", "doorframe_", "riser_", "pillar_")
failures = []


def check(ok, what):
    if not ok:
        failures.append(what)


def parse_obj(path):
    """Objects in file order: name, material, triangles (each three 0-based vertex indices)."""
    vertices, normals, objects = [], [], []
    with open(path, encoding="ascii") as f:
        for number, line in enumerate(f, 1):
            parts = line.split()
            if not parts or parts[0].startswith("#"):
                continue
            if parts[0] == "v":
                vertices.append(tuple(float(c) for c in parts[1:4]))
            elif parts[0] == "vn":
                normals.append(tuple(float(c) for c in parts[1:4]))
            elif parts[0] == "o":
                objects.append({"name": parts[1], "material": None, "triangles": []})
            elif parts[0] == "usemtl":
                objects[-1]["material"] = parts[1]
            elif parts[0] == "f":
                check(len(parts) == 4, "%s:%d: not a triangle" % (path, number))
                tri = []
                for corner in parts[1:]:
                    v, _, n = corner.split("/")
                    v, n = int(v), int(n)
                    check(1 <= v <= len(vertices), "%s:%d: bad vertex index %d" % (path, number, v))
                    check(1 <= n <= len(normals), "%s:%d: bad normal index %d" % (path, number, n))
                    tri.append(v - 1)
                objects[-1]["triangles"].append(tuple(tri))
    for o in objects:
        pts = [vertices[i] for t in o["triangles"] for i in t]
        o["min"] = tuple(min(p[k] for p in pts) for k in range(3))
        o["max"] = tuple(max(p[k] for p in pts) for k in range(3))
    return vertices, objects


def check_solids(path, vertices, objects):
    """Closed and outward: each directed edge once, its reverse once; positive signed volume."""
    for o in objects:
        edges = {}
        volume = 0.0
        for a, b, c in o["triangles"]:
            for e in ((a, b), (b, c), (c, a)):
                edges[e] = edges.get(e, 0) + 1
            pa, pb, pc = vertices[a], vertices[b], vertices[c]
            volume += (pa[0] * (pb[1] * pc[2] - pb[2] * pc[1]) - pa[1] * (pb[0] * pc[2] - pb[2] * pc[0])
                       + pa[2] * (pb[0] * pc[1] - pb[1] * pc[0])) / 6.0
        closed = all(n == 1 and edges.get((b, a)) == 1 for (a, b), n in edges.items())
        check(closed, "%s: %s is not a closed, consistently wound solid" % (path, o["name"]))
        check(volume > 0.0, "%s: %s is wound inwards (volume %g)" % (path, o["name"], volume))
        check(o["material"] is not None, "%s: %s has no material" % (path, o["name"]))


def overlaps(o, x0, x1, y0, y1, z0, z1):
    """Whether the object's box and the given box share interior (touching does not count)."""
    lo, hi = o["min"], o["max"]
    return lo[0] < x1 and hi[0] > x0 and lo[1] < y1 and hi[1] > y0 and lo[2] < z1 and hi[2] > z0


def segment_box_distance(p, q, o):
    """2D distance between segment p-q and the object's footprint, by dense sampling (1 cm)."""
    steps = max(1, int(math.hypot(q[0] - p[0], q[1] - p[1]) / 0.01))
    best = float("inf")
    for i in range(steps + 1):
        t = i / steps
        x, y = p[0] + t * (q[0] - p[0]), p[1] + t * (q[1] - p[1])
        dx = max(o["min"][0] - x, 0.0, x - o["max"][0])
        dy = max(o["min"][1] - y, 0.0, y - o["max"][1])
        best = min(best, math.hypot(dx, dy))
    return best


def regenerate(script, outputs):
    before = [open(p, "rb").read() for p in outputs]
    subprocess.run([sys.executable, script], check=True, stdout=subprocess.DEVNULL)
    after = [open(p, "rb").read() for p in outputs]
    for p, a, b in zip(outputs, before, after):
        check(a == b, "%s differs from what %s writes: regenerate and commit it" % (p, script))


def mtl_colours(path):
    colours, name = {}, None
    with open(path, encoding="ascii") as f:
        for line in f:
            parts = line.split()
            if parts and parts[0] == "newmtl":
                name = parts[1]
            elif parts and parts[0] == "Kd":
                colours[name] = [float(c) for c in parts[1:4]]
    return colours


def check_office(print_map):
    office = os.path.join(MODELS, "office")
    obj = os.path.join(office, "office.obj")
    regenerate(os.path.join(office, "generate_office.py"),
               [obj, os.path.join(office, "office.mtl"), os.path.join(office, "world.json")])
    vertices, objects = parse_obj(obj)
    check_solids(obj, vertices, objects)
    world = json.load(open(os.path.join(office, "world.json")))
    z0, z1 = world["grid"]["z_min"], world["grid"]["z_max"]
    solids = [o for o in objects if o["name"] != "floor_slab"]
    furniture = [o for o in solids if o["name"].startswith(FURNITURE)]
    rooms = generate_office.rooms()

    # materials: every one used is defined, colours agree with the .mtl
    mtl = mtl_colours(os.path.join(office, "office.mtl"))
    for o in objects:
        check(o["material"] in world["materials"], "office: %s uses undefined %s" % (o["name"], o["material"]))
    for name, m in world["materials"].items():
        check(mtl.get(name) == m["color"], "office: colour of %s differs between manifest and .mtl" % name)

    # the corridor is free over its whole length and width
    half = generate_office.CORRIDOR_HALF
    blocking = [o["name"] for o in solids if overlaps(o, 0.0, generate_office.CORRIDOR_END, -half, half, z0, z1)]
    check(not blocking, "office: corridor blocked by %s" % blocking)
    check(2 * half >= 1.6, "office: corridor narrower than 1.6 m")

    # door openings: free from the floor to the lintel, at least 0.9 m clear
    for r in rooms:
        y0, y1 = sorted((r["sign"] * half, r["sign"] * generate_office.ROOM_Y0))
        hit = [o["name"] for o in solids
               if overlaps(o, r["door_x0"], r["door_x1"], y0, y1, 0.0, generate_office.DOOR_H)]
        check(not hit, "office %d: door blocked by %s" % (r["number"], hit))
        check(r["door_x1"] - r["door_x0"] >= 0.9, "office %d: door narrower than 0.9 m" % r["number"])
        lintel = [o for o in solids if overlaps(o, r["door_x0"], r["door_x1"], y0, y1, generate_office.DOOR_H, 2.6)]
        check(len(lintel) >= 1, "office %d: no lintel" % r["number"])

    # a 1.2 m wide path from each door (from the corridor side) to its office's centre
    for r in rooms:
        p = (r["door"][0], r["sign"] * (half - 0.3))
        for o in furniture:
            if o["min"][2] < z1 and o["max"][2] > z0:
                d = segment_box_distance(p, r["centre"], o)
                check(d >= 0.6, "office %d: %s is %.2f m from the door-centre path" % (r["number"], o["name"], d))
    lobby_hit = [o["name"] for o in solids if overlaps(o, generate_office.WEST_X, -generate_office.WALL_T / 2, -1.5, 1.5, z0, z1)]
    check(not lobby_hit, "office: lobby band |y| < 1.5 blocked by %s" % lobby_hit)

    # furniture pieces do not intersect each other or the walls
    for i, a in enumerate(solids):
        for b in solids[i + 1:]:
            if overlaps(a, b["min"][0], b["max"][0], b["min"][1], b["max"][1], b["min"][2], b["max"][2]):
                failures.append("office: %s intersects %s" % (a["name"], b["name"]))

    # start pose: free for the robot's footprint; cameras inside the building
    s = world["start"]
    rad = 0.26
    near = [o["name"] for o in solids if overlaps(o, s["x"] - rad, s["x"] + rad, s["y"] - rad, s["y"] + rad, z0, z1)]
    check(not near, "office: start pose within the robot radius of %s" % near)
    lo = [min(o["min"][k] for o in objects) for k in range(3)]
    hi = [max(o["max"][k] for o in objects) for k in range(3)]
    for name, cam in world["cameras"].items():
        x, y, _ = cam["position"]
        inside = lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]
        check(inside or name == "overview", "office: camera %s outside the building" % name)
        inside_solid = [o["name"] for o in solids if overlaps(o, x - 0.01, x + 0.01, y - 0.01, y + 0.01,
                                                               cam["position"][2] - 0.01, cam["position"][2] + 0.01)]
        check(not inside_solid, "office: camera %s inside %s" % (name, inside_solid))

    tris = sum(len(o["triangles"]) for o in objects)
    print("office.obj: %d objects, %d triangles, %d vertices, bounds %s .. %s"
          % (len(objects), tris, len(vertices), tuple(lo), tuple(hi)))
    if print_map:
        print_occupancy(solids, lo, hi, z0, z1)


def print_occupancy(solids, lo, hi, z0, z1, cell=0.25):
    """Top view, north (+y) up: # plaster, G glass, M metal, w wood, C concrete, . free."""
    mark = {"plaster": "#", "glass": "G", "metal": "M", "wood": "w", "concrete": "C"}
    nx, ny = int(math.ceil((hi[0] - lo[0]) / cell)), int(math.ceil((hi[1] - lo[1]) / cell))
    print("occupancy %.2f m cells, z %.2f..%.2f, x %.2f..%.2f left to right, y %.2f..%.2f top to bottom"
          % (cell, z0, z1, lo[0], hi[0], hi[1], lo[1]))
    for j in reversed(range(ny)):
        y0 = lo[1] + j * cell
        row = []
        for i in range(nx):
            x0 = lo[0] + i * cell
            c = "."
            for o in solids:
                if overlaps(o, x0, x0 + cell, y0, y0 + cell, z0, z1):
                    c = mark[o["material"]]
                    if c == "#":
                        break
            row.append(c)
        print("".join(row))


def free_grid(solids, lo, hi, z0, z1, radius, cell=0.1):
    """Cells of `cell` metres over lo .. hi; a cell is blocked when its centre lies within
    `radius` of the footprint of a solid that reaches into the band z0 .. z1."""
    nx, ny = int(math.ceil((hi[0] - lo[0]) / cell)), int(math.ceil((hi[1] - lo[1]) / cell))
    blocked = bytearray(nx * ny)
    for o in solids:
        if not (o["min"][2] < z1 and o["max"][2] > z0):
            continue
        i0 = max(0, int((o["min"][0] - radius - lo[0]) / cell) - 1)
        i1 = min(nx - 1, int((o["max"][0] + radius - lo[0]) / cell) + 1)
        j0 = max(0, int((o["min"][1] - radius - lo[1]) / cell) - 1)
        j1 = min(ny - 1, int((o["max"][1] + radius - lo[1]) / cell) + 1)
        for j in range(j0, j1 + 1):
            y = lo[1] + (j + 0.5) * cell
            dy = max(o["min"][1] - y, 0.0, y - o["max"][1])
            for i in range(i0, i1 + 1):
                x = lo[0] + (i + 0.5) * cell
                dx = max(o["min"][0] - x, 0.0, x - o["max"][0])
                if dx * dx + dy * dy < radius * radius:
                    blocked[j * nx + i] = 1
    return {"lo": lo, "cell": cell, "nx": nx, "ny": ny, "blocked": blocked}


def grid_cell(grid, p):
    return (int((p[0] - grid["lo"][0]) / grid["cell"]), int((p[1] - grid["lo"][1]) / grid["cell"]))


def reachable(grid, start, cut=None):
    """The set of cells 4-connected to the start's cell; `cut` (x0, x1, y0, y1) blocks more."""
    nx, ny, blocked = grid["nx"], grid["ny"], grid["blocked"]
    lo, cell = grid["lo"], grid["cell"]

    def free(i, j):
        if not (0 <= i < nx and 0 <= j < ny) or blocked[j * nx + i]:
            return False
        if cut is not None:
            x, y = lo[0] + (i + 0.5) * cell, lo[1] + (j + 0.5) * cell
            if cut[0] <= x <= cut[1] and cut[2] <= y <= cut[3]:
                return False
        return True

    s = grid_cell(grid, start)
    seen = {s} if free(*s) else set()
    todo = list(seen)
    while todo:
        i, j = todo.pop()
        for c in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)):
            if c not in seen and free(*c):
                seen.add(c)
                todo.append(c)
    return seen


def check_institute(print_map):
    gi = generate_institute
    folder = os.path.join(MODELS, "institute")
    obj = os.path.join(folder, "institute.obj")
    regenerate(os.path.join(folder, "generate_institute.py"),
               [obj, os.path.join(folder, "institute.mtl"), os.path.join(folder, "world.json")])
    vertices, objects = parse_obj(obj)
    check_solids(obj, vertices, objects)
    world = json.load(open(os.path.join(folder, "world.json")))
    robot = json.load(open(os.path.join(folder, world["robot"])))
    z0, z1 = world["grid"]["z_min"], world["grid"]["z_max"]
    solids = [o for o in objects if o["name"] != "floor_slab"]
    furniture = [o for o in solids if not o["name"].startswith(STRUCTURE)]
    names = [o["name"] for o in objects]
    check(len(set(names)) == len(names), "institute: object names are not unique")

    # materials: every one used is defined, colours agree with the .mtl, glass and at least two
    # different sonar behaviours are used
    mtl = mtl_colours(os.path.join(folder, "institute.mtl"))
    used = set(o["material"] for o in objects)
    for o in objects:
        check(o["material"] in world["materials"], "institute: %s uses undefined %s" % (o["name"], o["material"]))
    for name, m in world["materials"].items():
        check(mtl.get(name) == m["color"], "institute: colour of %s differs between manifest and .mtl" % name)
    sonars = set(tuple(sorted(world["materials"][m]["sonar"].items())) for m in used if m in world["materials"])
    check("glass" in used, "institute: no glass")
    check(len(sonars) >= 2, "institute: fewer than two sonar behaviours in use")

    # the ring: four free corridors; the north one has a bench and bins along its north wall
    bands = {
        "west corridor": (gi.X_WCOR[0], gi.X_WCOR[1], gi.Y_SCOR[0], gi.Y_NCOR[1]),
        "north corridor": (gi.X_WCOR[0], gi.X_ECOR[1], gi.Y_NCOR[0], gi.Y_NCOR[1] - 0.45),
        "south corridor": (gi.X_WCOR[0], gi.X_ECOR[1], gi.Y_SCOR[0], gi.Y_SCOR[1]),
        "east corridor": (gi.RISER[1], gi.X_ECOR[1], gi.Y_SCOR[0], gi.Y_NCOR[1]),
        "east corridor south of the riser": (gi.X_ECOR[0], gi.X_ECOR[1], gi.Y_SCOR[0], gi.RISER[2]),
        "east corridor north of the riser": (gi.X_ECOR[0], gi.X_ECOR[1], gi.RISER[3], gi.Y_NCOR[1]),
    }
    for what, (x0, x1, y0, y1) in bands.items():
        hit = [o["name"] for o in solids if overlaps(o, x0, x1, y0, y1, z0, z1)]
        check(not hit, "institute: %s blocked by %s" % (what, hit))

    # passages: the narrow ones 1.0 .. 1.3 m, the wide ones at least 3 m
    narrow = {"hall door": gi.HALL_DOOR[1] - gi.HALL_DOOR[0], "pinch at the riser": gi.X_ECOR[1] - gi.RISER[1],
              "lab B door": gi.LAB_B_DOOR[1] - gi.LAB_B_DOOR[0], "office door": gi.DOOR_W,
              "workshop door": gi.WORKSHOP_DOOR[1] - gi.WORKSHOP_DOOR[0]}
    wide = {"hall opening": gi.HALL_OPENING[1] - gi.HALL_OPENING[0], "west corridor": gi.X_WCOR[1] - gi.X_WCOR[0],
            "north corridor": gi.Y_NCOR[1] - gi.Y_NCOR[0]}
    for what, w in narrow.items():
        check(1.0 - 1e-9 <= w <= 1.3 + 1e-9, "institute: %s is %.2f m, not narrow (1.0 .. 1.3)" % (what, w))
    for what, w in wide.items():
        check(w >= 3.0, "institute: %s is %.2f m, not wide (3 m or more)" % (what, w))

    # openings: free from the floor to their head, something above it; (name, x0, x1, y0, y1, head)
    openings = [("hall door", gi.X_HALL[1], gi.X_WCOR[0]) + gi.HALL_DOOR + (gi.DOOR_H,),
                ("hall opening", gi.X_HALL[1], gi.X_WCOR[0]) + gi.HALL_OPENING + (gi.WIDE_H,),
                ("lab_a door",) + gi.LAB_A_DOOR + (gi.Y_CORE[1], gi.Y_NCOR[0], gi.DOOR_H),
                ("lab_b door",) + gi.LAB_B_DOOR + (gi.Y_SCOR[1], gi.Y_CORE[0], gi.DOOR_H),
                ("lab door", gi.LAB_A_SPLIT, gi.LAB_A_SPLIT + gi.WALL_T) + gi.LAB_LINK_DOOR + (gi.DOOR_H,)]
    for name, door in (("workshop", gi.WORKSHOP_DOOR), ("arena", gi.ARENA_DOOR), ("server", gi.SERVER_DOOR)):
        openings.append(("%s door" % name, gi.X_ECOR[1], gi.X_WING[0]) + door + (gi.DOOR_H,))
    for r in gi.row_rooms():
        y0, y1 = sorted((r["face"], r["face"] - r["sign"] * gi.WALL_T))
        openings.append(("%s door" % r["name"], r["door_x0"], r["door_x1"], y0, y1, gi.DOOR_H))
    eps = 1e-6  # the .obj has 0.1 mm coordinates
    for name, x0, x1, y0, y1, head in openings:
        hit = [o["name"] for o in solids if overlaps(o, x0 + eps, x1 - eps, y0, y1, 0.0, head)]
        check(not hit, "institute: %s blocked by %s" % (name, hit))
        above = [o for o in solids if overlaps(o, x0, x1, y0, y1, head, gi.WALL_H)]
        check(len(above) >= 1, "institute: %s has nothing above it" % name)

    # a 1.2 m wide path from each door (from the corridor side) to its room's centre
    for r in gi.rooms():
        (dx, dy), (cx, cy) = r["door"], r["centre"]
        if r["wall"] == "x":
            p = (dx, dy - math.copysign(0.36, cy - dy))
        else:
            p = (dx - math.copysign(0.36, cx - dx), dy)
        for o in furniture:
            if o["min"][2] < z1 and o["max"][2] > z0:
                d = segment_box_distance(p, r["centre"], o)
                check(d >= 0.6, "institute %s: %s is %.2f m from the door-centre path" % (r["name"], o["name"], d))

    # no two solids intersect
    for i, a in enumerate(solids):
        for b in solids[i + 1:]:
            if overlaps(a, b["min"][0], b["max"][0], b["min"][1], b["max"][1], b["min"][2], b["max"][2]):
                failures.append("institute: %s intersects %s" % (a["name"], b["name"]))

    # start pose: free for the robot's footprint; cameras inside the building, not in a solid
    s = world["start"]
    rad = robot["radius"]
    near = [o["name"] for o in solids if overlaps(o, s["x"] - rad, s["x"] + rad, s["y"] - rad, s["y"] + rad, z0, z1)]
    check(not near, "institute: start pose within the robot radius of %s" % near)
    lo = [min(o["min"][k] for o in objects) for k in range(3)]
    hi = [max(o["max"][k] for o in objects) for k in range(3)]
    check(3 <= len(world["cameras"]) <= 4, "institute: %d cameras, not 3 or 4" % len(world["cameras"]))
    for name, cam in world["cameras"].items():
        x, y, z = cam["position"]
        inside = lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]
        check(inside or name == "overview", "institute: camera %s outside the building" % name)
        inside_solid = [o["name"] for o in solids if overlaps(o, x - 0.01, x + 0.01, y - 0.01, y + 0.01, z - 0.01, z + 0.01)]
        check(not inside_solid, "institute: camera %s inside %s" % (name, inside_solid))

    # reachability with the B21's radius: every room, the mission, the ring both ways round
    grid = free_grid(solids, lo, hi, z0, z1, rad)
    start = (s["x"], s["y"])
    seen = reachable(grid, start)
    for r in gi.rooms():
        check(grid_cell(grid, r["centre"]) in seen, "institute: %s's centre %s not reachable" % (r["name"], r["centre"]))
    mission_path = os.path.join(MODELS, "..", "samples", "missions", "institute-rounds.json")
    mission = json.load(open(mission_path))
    for k, g in enumerate(mission["goals"], 1):
        check(grid_cell(grid, (g["x"], g["y"])) in seen, "institute-rounds.json: goal %d not reachable" % k)
    check(grid_cell(grid, (mission["start"]["x"], mission["start"]["y"])) in seen,
          "institute-rounds.json: start not reachable")
    ny = (gi.Y_NCOR[0] + gi.Y_NCOR[1]) / 2
    sy = (gi.Y_SCOR[0] + gi.Y_SCOR[1]) / 2
    west, east = (gi.X_WCOR[0] + gi.X_WCOR[1]) / 2, (gi.X_ECOR[0] + gi.X_ECOR[1]) / 2
    for what, cut, a, b in (("north", (30.0, 30.1, gi.Y_NCOR[0], gi.Y_NCOR[1]), (west, ny), (east, ny)),
                            ("south", (30.0, 30.1, gi.Y_SCOR[0], gi.Y_SCOR[1]), (west, sy), (east, sy))):
        around = reachable(grid, a, cut)
        check(grid_cell(grid, b) in around, "institute: with the %s corridor cut the ring is no loop" % what)

    tris = sum(len(o["triangles"]) for o in objects)
    print("institute.obj: %d objects, %d triangles, %d vertices, bounds %s .. %s"
          % (len(objects), tris, len(vertices), tuple(lo), tuple(hi)))
    if print_map:
        print_occupancy(solids, lo, hi, z0, z1)


def check_b21():
    b21 = os.path.join(MODELS, "b21")
    obj = os.path.join(b21, "b21.obj")
    regenerate(os.path.join(b21, "generate_b21.py"),
               [obj, os.path.join(b21, "b21.mtl"), os.path.join(b21, "b21.json")])
    vertices, objects = parse_obj(obj)
    check_solids(obj, vertices, objects)
    robot = json.load(open(os.path.join(b21, "b21.json")))
    by_name = {o["name"]: o for o in objects}
    top = max(v[2] for v in vertices)
    reach = max(math.hypot(v[0], v[1]) for v in vertices)
    check(abs(top - robot["height"]) < 1e-3, "b21: mesh top %.4f != height %.4f" % (top, robot["height"]))
    check(min(v[2] for v in vertices) >= 0.0, "b21: mesh below the floor")
    check(reach <= robot["radius"] + 0.03, "b21: mesh reaches %.3f m from the centre" % reach)
    base = by_name["base"]
    check(abs(base["max"][0] - robot["radius"]) < 1e-3, "b21: base radius differs from 'radius'")

    # lasers: each pose inside its scanner box
    for laser in robot["lasers"]:
        p = laser["pose"]
        o = by_name["laser_" + laser["name"]]
        inside = all(o["min"][k] < (p["x"], p["y"], p["z"])[k] < o["max"][k] for k in range(3))
        check(inside, "b21: laser %s pose outside its box" % laser["name"])

    # sonars: transducer i faces first_deg + i * 360/count at the ring's height
    ring = robot["sonar_ring"]
    for i in range(ring["count"]):
        o = by_name["sonar_%02d" % i]
        cx, cy, cz = ((o["min"][k] + o["max"][k]) / 2 for k in range(3))
        want = math.radians(ring["first_deg"] + 360.0 * i / ring["count"])
        got = math.atan2(cy, cx)
        check(abs(math.remainder(got - want, 2 * math.pi)) < 1e-3, "b21: sonar %d at the wrong angle" % i)
        check(abs(cz - ring["z"]) < 1e-3, "b21: sonar %d at the wrong height" % i)
        check(abs(math.hypot(cx, cy) - ring["radius"]) < 0.02, "b21: sonar %d off the ring" % i)

    tris = sum(len(o["triangles"]) for o in objects)
    print("b21.obj: %d objects, %d triangles, height %.3f m, reach %.3f m" % (len(objects), tris, top, reach))


def main():
    check_office("--map" in sys.argv[1:])
    check_institute("--map" in sys.argv[1:])
    check_b21()
    for f in failures:
        print("FAIL " + f)
    print("ok" if not failures else "%d failures" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
