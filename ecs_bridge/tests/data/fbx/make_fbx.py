#!/usr/bin/env python3
"""Writes the hand-made FBX test files of this folder (no FBX exporter runs here).

Each model is a tree of FBX nodes written out by hand below; `ascii()` prints it as an
ASCII FBX 7.4 file, `binary()` as a binary FBX 7.4 file (32-bit record offsets, no array
compression), following the public descriptions of both layouts. Run it from anywhere:
`python3 ecs_bridge/tests/data/fbx/make_fbx.py`; it rewrites every file it makes.
"""

import base64
import os
import struct
import zlib

HERE = os.path.dirname(os.path.abspath(__file__))


# ---- typed values ----

class I(int):  # 32-bit integer
    pass


class L(int):  # 64-bit integer (object ids)
    pass


class D(float):  # double
    pass


class Raw(bytes):  # raw bytes (embedded content)
    pass


class Arr:  # array of doubles ('d') or 32-bit integers ('i')
    def __init__(self, kind, values):
        self.kind, self.values = kind, list(values)


def node(name, *props, children=None):
    return (name, list(props), children)


def P(name, type_, label, flags, *values):
    """A Properties70 entry."""
    return node("P", name, type_, label, flags, *values)


def props70(*entries):
    return node("Properties70", children=list(entries))


def obj_name(cls, name):
    """Object names: 'Class::Name' in ASCII, 'Name\\x00\\x01Class' in binary (fixed up there)."""
    return ObjName(cls, name)


class ObjName:
    def __init__(self, cls, name):
        self.cls, self.name = cls, name


# ---- ASCII ----

def ascii_value(v):
    if isinstance(v, ObjName):
        return '"%s::%s"' % (v.cls, v.name)
    if isinstance(v, Raw):
        return '"%s"' % base64.b64encode(bytes(v)).decode()
    if isinstance(v, str):
        return '"%s"' % v.replace('"', "&quot;")
    if isinstance(v, float):
        return repr(float(v))
    return str(int(v))


def ascii_node(n, depth, out):
    name, props, children = n
    tab = "\t" * depth
    if len(props) == 1 and isinstance(props[0], Arr):
        arr = props[0]
        values = ",".join(ascii_value(D(x) if arr.kind == "d" else I(x)) for x in arr.values)
        out.append("%s%s: *%d {\n%s\ta: %s\n%s}\n" % (tab, name, len(arr.values), tab, values, tab))
        return
    line = "%s%s: %s" % (tab, name, ", ".join(ascii_value(v) for v in props))
    if children is None:
        out.append(line.rstrip() + "\n")
        return
    out.append(line.rstrip() + " {\n")
    for c in children:
        ascii_node(c, depth + 1, out)
    out.append(tab + "}\n")


def ascii(nodes):
    out = ["; FBX 7.4.0 project file\n; hand-written test file (see README.md)\n"]
    for n in nodes:
        ascii_node(n, 0, out)
    return "".join(out).encode()


# ---- binary ----

def binary_prop(v):
    if isinstance(v, ObjName):
        s = v.name.encode() + b"\x00\x01" + v.cls.encode()
        return b"S" + struct.pack("<I", len(s)) + s
    if isinstance(v, Raw):
        return b"R" + struct.pack("<I", len(v)) + bytes(v)
    if isinstance(v, str):
        s = v.encode()
        return b"S" + struct.pack("<I", len(s)) + s
    if isinstance(v, Arr):
        fmt = "<%d%s" % (len(v.values), "d" if v.kind == "d" else "i")
        data = struct.pack(fmt, *v.values)
        return v.kind.encode() + struct.pack("<III", len(v.values), 0, len(data)) + data
    if isinstance(v, L):
        return b"L" + struct.pack("<q", v)
    if isinstance(v, float):
        return b"D" + struct.pack("<d", v)
    return b"I" + struct.pack("<i", v)


NULL_RECORD = b"\x00" * 13


def binary_node(n, offset):
    name, props, children = n
    prop_bytes = b"".join(binary_prop(v) for v in props)
    head_len = 13 + len(name)
    body = b""
    if children is not None:
        at = offset + head_len + len(prop_bytes)
        for c in children:
            b = binary_node(c, at)
            body += b
            at += len(b)
        body += NULL_RECORD
    end = offset + head_len + len(prop_bytes) + len(body)
    head = struct.pack("<IIIB", end, len(props), len(prop_bytes), len(name)) + name.encode()
    return head + prop_bytes + body


def binary(nodes):
    out = b"Kaydara FBX Binary  \x00\x1a\x00" + struct.pack("<I", 7400)
    for n in nodes:
        out += binary_node(n, len(out))
    out += NULL_RECORD
    # Footer: an id, padding to 16 bytes, the version again and the magic tail.
    out += b"\xfa\xbc\xab\x09\xd0\xc8\xd4\x66\xb1\x76\xfb\x83\x1c\xf7\x26\x7e"
    out += b"\x00" * ((16 - len(out) % 16) % 16 or 16)
    out += struct.pack("<I", 7400) + b"\x00" * 120
    out += b"\xf8\x5a\x8c\x6a\xde\xf5\xd9\x7e\xec\xe9\x0c\xe3\x75\x8f\x29\x0b"
    return out


# ---- images ----

def png(width, height, pixel):
    """An RGBA8 PNG; `pixel(x, y)` gives (r, g, b, a)."""
    rows = b"".join(b"\x00" + b"".join(bytes(pixel(x, y)) for x in range(width)) for y in range(height))

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    header = struct.pack(">IIBBBBB", width, height, 8, 6, 0, 0, 0)
    return b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b"")


CHECKER = png(4, 4, lambda x, y: (255, 255, 255, 255) if (x + y) % 2 == 0 else (200, 30, 30, 255))
METAL = png(2, 2, lambda x, y: (64 * (x + 2 * y), 0, 0, 255))
ROUGH = png(2, 2, lambda x, y: (255 - 60 * (x + 2 * y), 0, 0, 255))


# ---- scene pieces ----

def header(up_axis=1, front_axis=2, front_sign=1, unit_cm=100.0):
    """FBXHeaderExtension and GlobalSettings; UnitScaleFactor is centimetres per unit."""
    return [
        node("FBXHeaderExtension", children=[
            node("FBXHeaderVersion", I(1003)),
            node("FBXVersion", I(7400)),
            node("Creator", "ecs_bridge make_fbx.py (hand-written)"),
        ]),
        node("GlobalSettings", children=[
            node("Version", I(1000)),
            props70(
                P("UpAxis", "int", "Integer", "", I(up_axis)),
                P("UpAxisSign", "int", "Integer", "", I(1)),
                P("FrontAxis", "int", "Integer", "", I(front_axis)),
                P("FrontAxisSign", "int", "Integer", "", I(front_sign)),
                P("CoordAxis", "int", "Integer", "", I(0)),
                P("CoordAxisSign", "int", "Integer", "", I(1)),
                P("UnitScaleFactor", "double", "Number", "", D(unit_cm)),
                P("OriginalUnitScaleFactor", "double", "Number", "", D(unit_cm)),
            ),
        ]),
    ]


def model(id_, name, translation=(0, 0, 0), rotation=(0, 0, 0), scale=(1, 1, 1)):
    return node("Model", L(id_), obj_name("Model", name), "Mesh", children=[
        node("Version", I(232)),
        props70(
            P("Lcl Translation", "Lcl Translation", "", "A", *map(D, translation)),
            P("Lcl Rotation", "Lcl Rotation", "", "A", *map(D, rotation)),
            P("Lcl Scaling", "Lcl Scaling", "", "A", *map(D, scale)),
        ),
        node("Shading", "Y"),
        node("Culling", "CullingOff"),
    ])


def layer_element(kind, index, name, mapping, reference, data_name, data, index_name=None, indices=None):
    children = [
        node("Version", I(101)),
        node("Name", name),
        node("MappingInformationType", mapping),
        node("ReferenceInformationType", reference),
        node(data_name, Arr("d" if kind != "LayerElementMaterial" else "i", data)),
    ]
    if index_name:
        children.append(node(index_name, Arr("i", indices)))
    return node(kind, I(index), children=children)


def layer(index, *elements):
    return node("Layer", I(index), children=[node("Version", I(100))] + [
        node("LayerElement", children=[node("Type", kind), node("TypedIndex", I(typed))]) for kind, typed in elements
    ])


def polygon_indices(faces):
    out = []
    for face in faces:
        out += list(face[:-1]) + [-face[-1] - 1]
    return out


def geometry(id_, name, positions, faces, normals, uv0=None, uv1=None, colors=None, materials=None):
    """A mesh; per-corner normals, UV sets and colours (ByPolygonVertex), per-face materials."""
    children = [
        node("Vertices", Arr("d", [c for p in positions for c in p])),
        node("PolygonVertexIndex", Arr("i", polygon_indices(faces))),
        node("GeometryVersion", I(124)),
        layer_element("LayerElementNormal", 0, "", "ByPolygonVertex", "Direct", "Normals",
                      [c for n in normals for c in n]),
    ]
    layer0 = [("LayerElementNormal", 0)]
    layer1 = []
    if uv0:
        values, indices = uv0
        children.append(layer_element("LayerElementUV", 0, "UVMap", "ByPolygonVertex", "IndexToDirect", "UV",
                                      [c for uv in values for c in uv], "UVIndex", indices))
        layer0.append(("LayerElementUV", 0))
    if uv1:
        children.append(layer_element("LayerElementUV", 1, "Lightmap", "ByPolygonVertex", "Direct", "UV",
                                      [c for uv in uv1 for c in uv]))
        layer1.append(("LayerElementUV", 1))
    if colors:
        children.append(layer_element("LayerElementColor", 0, "Col", "ByPolygonVertex", "Direct", "Colors",
                                      [c for col in colors for c in col]))
        layer0.append(("LayerElementColor", 0))
    if materials is not None:
        children.append(layer_element("LayerElementMaterial", 0, "", "ByPolygon", "IndexToDirect", "Materials",
                                      materials))
        layer0.append(("LayerElementMaterial", 0))
    children.append(layer(0, *layer0))
    if layer1:
        children.append(layer(1, *layer1))
    return node("Geometry", L(id_), obj_name("Geometry", name), "Mesh", children=children)


def phong(id_, name, diffuse, shininess=20.0, specular=(0.2, 0.2, 0.2), model_name="phong", extra=()):
    return node("Material", L(id_), obj_name("Material", name), "", children=[
        node("Version", I(102)),
        node("ShadingModel", model_name),
        node("MultiLayer", I(0)),
        props70(
            P("DiffuseColor", "Color", "", "A", *map(D, diffuse)),
            P("DiffuseFactor", "Number", "", "A", D(1.0)),
            P("SpecularColor", "Color", "", "A", *map(D, specular)),
            P("ShininessExponent", "Number", "", "A", D(shininess)),
            *extra,
        ),
    ])


def texture(id_, name, file_name, video_id=None):
    children = [
        node("Type", "TextureVideoClip"),
        node("Version", I(202)),
        node("TextureName", obj_name("Texture", name)),
        props70(P("UVSet", "KString", "", "", "UVMap")),
        node("Media", obj_name("Video", name)),
        node("FileName", file_name),
        node("RelativeFilename", file_name),
    ]
    return node("Texture", L(id_), obj_name("Texture", name), "", children=children)


def video(id_, name, file_name, content):
    return node("Video", L(id_), obj_name("Video", name), "Clip", children=[
        node("Type", "Clip"),
        node("FileName", file_name),
        node("RelativeFilename", file_name),
        node("Content", Raw(content)),
    ])


def connections(*links):
    out = []
    for link in links:
        if len(link) == 2:
            out.append(node("C", "OO", L(link[0]), L(link[1])))
        else:
            out.append(node("C", "OP", L(link[0]), L(link[1]), link[2]))
    return node("Connections", children=out)


# ---- the cube: two materials, a texture, two UV sets, vertex colours ----

CUBE_POSITIONS = [(-1, -1, -1), (1, -1, -1), (1, 1, -1), (-1, 1, -1), (-1, -1, 1), (1, -1, 1), (1, 1, 1), (-1, 1, 1)]
CUBE_FACES = [  # counter-clockwise seen from outside
    ((4, 5, 6, 7), (0, 0, 1)),
    ((1, 0, 3, 2), (0, 0, -1)),
    ((5, 1, 2, 6), (1, 0, 0)),
    ((0, 4, 7, 3), (-1, 0, 0)),
    ((3, 7, 6, 2), (0, 1, 0)),  # top: the second material
    ((0, 1, 5, 4), (0, -1, 0)),
]


def cube_geometry(id_, scale=1.0):
    faces = [f for f, _ in CUBE_FACES]
    normals = [n for _, n in CUBE_FACES for _ in range(4)]
    uv0 = ([(0, 0), (1, 0), (1, 1), (0, 1)], [0, 1, 2, 3] * 6)
    uv1 = [((i % 3 + c[0]) / 3.0, (i // 3 + c[1]) / 2.0) for i in range(6) for c in [(0, 0), (1, 0), (1, 1), (0, 1)]]
    colors = [(1.0, 1.0, 1.0, 1.0) if i < 4 else (0.5, 1.0, 0.5, 1.0) for i in range(6) for _ in range(4)]
    positions = [tuple(scale * c for c in p) for p in CUBE_POSITIONS]
    return geometry(id_, "Cube", positions, faces, normals, uv0, uv1, colors, [0, 0, 0, 0, 1, 0])


def cube(embedded):
    objects = [
        cube_geometry(1000),
        model(2000, "Cube"),
        phong(3000, "Checker", (0.8, 0.8, 0.8), shininess=50.0),
        phong(3001, "Green", (0.1, 0.6, 0.2), model_name="lambert", specular=(0, 0, 0),
              extra=[P("EmissiveColor", "Color", "", "A", D(0.0), D(0.1), D(0.0))]),
        texture(4000, "Checker", "checker.png"),
    ]
    links = [(2000, 0), (1000, 2000), (3000, 2000), (3001, 2000), (4000, 3000, "DiffuseColor")]
    if embedded:
        objects.append(video(5000, "Checker", "checker_embedded.png", CHECKER))
        links.append((5000, 4000))
    return header() + [node("Objects", children=objects), connections(*links)]


# ---- a two-level hierarchy ----

def hierarchy():
    quad = geometry(1000, "Quad", [(-0.5, 0, -0.5), (0.5, 0, -0.5), (0.5, 0, 0.5), (-0.5, 0, 0.5)],
                    [(0, 3, 2, 1)], [(0, 1, 0)] * 4)
    objects = [
        quad,
        model(2000, "Parent", translation=(1, 2, 3), rotation=(0, 90, 0)),
        model(2001, "Child", translation=(0, 1, 0), scale=(2, 2, 2)),
        model(2002, "Grandchild", translation=(0.5, 0, 0)),
        phong(3000, "Grey", (0.5, 0.5, 0.5)),
    ]
    links = [(2000, 0), (2001, 2000), (2002, 2001), (1000, 2001), (1000, 2002), (3000, 2001), (3000, 2002)]
    return header() + [node("Objects", children=objects), connections(*links)]


# ---- centimetres and Z up ----

def cm_z_up():
    # A box 100 x 100 x 200 cm standing on the ground (z from 0 to 200), its node 300 cm
    # along +X and 50 cm up (+Z); right-handed Z up (X right, -Y front), as 3ds Max and
    # Blender write it.
    positions = [(x * 50.0, y * 50.0, 100.0 + z * 100.0) for (x, y, z) in CUBE_POSITIONS]
    faces = [f for f, _ in CUBE_FACES]
    normals = [n for _, n in CUBE_FACES for _ in range(4)]
    objects = [
        geometry(1000, "Tower", positions, faces, normals),
        model(2000, "Tower", translation=(300, 0, 50)),
        phong(3000, "Stone", (0.6, 0.6, 0.55)),
    ]
    links = [(2000, 0), (1000, 2000), (3000, 2000)]
    return header(up_axis=2, front_axis=1, front_sign=-1, unit_cm=1.0) + [node("Objects", children=objects), connections(*links)]


# ---- a 3ds Max PBR metal/rough material with embedded maps ----

def pbr():
    quad = geometry(1000, "Plate", [(-1, 0, -1), (1, 0, -1), (1, 0, 1), (-1, 0, 1)], [(0, 3, 2, 1)],
                    [(0, 1, 0)] * 4, uv0=([(0, 0), (1, 0), (1, 1), (0, 1)], [0, 1, 2, 3]))
    material = node("Material", L(3000), obj_name("Material", "Metal"), "", children=[
        node("Version", I(102)),
        node("ShadingModel", "unknown"),
        node("MultiLayer", I(0)),
        props70(
            P("3dsMax|ClassIDa", "int", "Integer", "", I(struct.unpack("<i", struct.pack("<I", 0xD00F1E00))[0])),
            P("3dsMax|ClassIDb", "int", "Integer", "", I(struct.unpack("<i", struct.pack("<I", 0xBE77E500))[0])),
            P("3dsMax|main|base_color", "ColorAndAlpha", "", "A", D(0.5), D(0.25), D(1.0), D(1.0)),
            P("3dsMax|main|metalness", "Float", "", "A", D(0.75)),
            P("3dsMax|main|roughness", "Float", "", "A", D(0.3)),
            P("3dsMax|main|emit_color", "ColorAndAlpha", "", "A", D(0.0), D(0.0), D(0.0), D(1.0)),
        ),
    ])
    objects = [
        quad,
        model(2000, "Plate"),
        material,
        texture(4000, "MetalMap", "metal.png"),
        video(5000, "MetalMap", "metal.png", METAL),
        texture(4001, "RoughMap", "rough.png"),
        video(5001, "RoughMap", "rough.png", ROUGH),
    ]
    links = [(2000, 0), (1000, 2000), (3000, 2000), (4000, 3000, "3dsMax|main|metalness_map"),
             (5000, 4000), (4001, 3000, "3dsMax|main|roughness_map"), (5001, 4001)]
    return header() + [node("Objects", children=objects), connections(*links)]


def write(name, data):
    with open(os.path.join(HERE, name), "wb") as f:
        f.write(data)


if __name__ == "__main__":
    write("checker.png", CHECKER)
    write("cube.fbx", ascii(cube(embedded=False)))
    write("cube_embedded_binary.fbx", binary(cube(embedded=True)))
    write("hierarchy.fbx", ascii(hierarchy()))
    write("cm_z_up.fbx", ascii(cm_z_up()))
    write("pbr_embedded.fbx", ascii(pbr()))
