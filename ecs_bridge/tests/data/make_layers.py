# Writes layers_quads.gltf: four unit quads whose materials use the layered extensions
# (KHR_materials_ior, _specular, _clearcoat, _sheen), one of them with textures: a 2x2 PNG
# used as the clear coat texture (linear, red) and the sheen colour texture (sRGB).
import base64, json, struct, zlib

def png_rgba(w, h, texels):
    raw = b''.join(b'\0' + bytes(texels[y * w * 4:(y + 1) * w * 4]) for y in range(h))
    chunk = lambda t, d: struct.pack('>I', len(d)) + t + d + struct.pack('>I', zlib.crc32(t + d) & 0xffffffff)
    return (b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0))
            + chunk(b'IDAT', zlib.compress(raw)) + chunk(b'IEND', b''))

pos = [0,0,0, 1,0,0, 0,1,0, 1,1,0]
nrm = [0,0,1]*4
uv = [0,1, 1,1, 0,0, 1,0]
idx = [0,1,2, 2,1,3]
buf = struct.pack('<12f', *pos) + struct.pack('<12f', *nrm) + struct.pack('<8f', *uv) + struct.pack('<6H', *idx) + b'\0\0'
png = png_rgba(2, 2, [255,128,0,255]*4)
materials = [
  {"name": "glass", "extensions": {"KHR_materials_ior": {"ior": 1.33},
     "KHR_materials_specular": {"specularFactor": 0.5, "specularColorFactor": [1.0, 0.5, 0.25]}}},
  {"name": "car paint", "pbrMetallicRoughness": {"baseColorFactor": [0.6, 0.0, 0.0, 1], "metallicFactor": 0.3},
   "extensions": {"KHR_materials_clearcoat": {"clearcoatFactor": 1.0, "clearcoatRoughnessFactor": 0.05}}},
  {"name": "velvet", "extensions": {"KHR_materials_sheen": {"sheenColorFactor": [0.8, 0.1, 0.4], "sheenRoughnessFactor": 0.6}}},
  {"name": "textured", "extensions": {
     "KHR_materials_clearcoat": {"clearcoatFactor": 0.5, "clearcoatTexture": {"index": 0}},
     "KHR_materials_sheen": {"sheenColorFactor": [1, 1, 1], "sheenColorTexture": {"index": 0}}}},
]
doc = {
  "asset": {"version": "2.0", "generator": "make_layers.py"},
  "extensionsUsed": ["KHR_materials_ior", "KHR_materials_specular", "KHR_materials_clearcoat", "KHR_materials_sheen"],
  "scene": 0, "scenes": [{"nodes": [0, 1, 2, 3]}],
  "nodes": [{"name": m["name"], "mesh": i, "translation": [1.5 * i, 0, 0]} for i, m in enumerate(materials)],
  "meshes": [{"name": m["name"], "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2},
              "indices": 3, "material": i}]} for i, m in enumerate(materials)],
  "materials": materials,
  "textures": [{"source": 0}],
  "images": [{"uri": "data:image/png;base64," + base64.b64encode(png).decode()}],
  "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                  {"buffer": 0, "byteOffset": 96, "byteLength": 32}, {"buffer": 0, "byteOffset": 128, "byteLength": 12}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
    {"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"},
    {"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}],
}
open("layers_quads.gltf", "w").write(json.dumps(doc, indent=1) + "\n")
