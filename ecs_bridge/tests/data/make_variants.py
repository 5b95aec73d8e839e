# Writes variants_quad.gltf: a unit quad whose one material switches between three
# KHR_materials_variants ("Red" default, "Green", "Blue"), plus a second quad without mappings.
import base64, json, struct
pos = [0,0,0, 1,0,0, 0,1,0, 1,1,0]
nrm = [0,0,1]*4
idx = [0,1,2, 2,1,3]
buf = struct.pack('<12f', *pos) + struct.pack('<12f', *nrm) + struct.pack('<6H', *idx) + b'\0\0'
doc = {
  "asset": {"version": "2.0", "generator": "make_variants.py"},
  "extensionsUsed": ["KHR_materials_variants"],
  "extensions": {"KHR_materials_variants": {"variants": [{"name": "Red"}, {"name": "Green"}, {"name": "Blue"}]}},
  "scene": 0, "scenes": [{"nodes": [0, 1]}],
  "nodes": [{"name": "switching", "mesh": 0}, {"name": "plain", "mesh": 1, "translation": [1.5, 0, 0]}],
  "meshes": [
    {"name": "quad", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 0,
      "extensions": {"KHR_materials_variants": {"mappings": [
        {"material": 1, "variants": [1]}, {"material": 2, "variants": [2]}]}}}]},
    {"name": "plain quad", "primitives": [{"attributes": {"POSITION": 0, "NORMAL": 1}, "indices": 2, "material": 3}]}],
  "materials": [
    {"name": "red", "pbrMetallicRoughness": {"baseColorFactor": [1, 0, 0, 1], "metallicFactor": 0}},
    {"name": "green", "pbrMetallicRoughness": {"baseColorFactor": [0, 1, 0, 1], "metallicFactor": 0}},
    {"name": "blue", "pbrMetallicRoughness": {"baseColorFactor": [0, 0, 1, 1], "metallicFactor": 0}},
    {"name": "grey", "pbrMetallicRoughness": {"baseColorFactor": [0.5, 0.5, 0.5, 1], "metallicFactor": 0}}],
  "buffers": [{"byteLength": len(buf), "uri": "data:application/octet-stream;base64," + base64.b64encode(buf).decode()}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 48},
                  {"buffer": 0, "byteOffset": 96, "byteLength": 12}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [0,0,0], "max": [1,1,0]},
    {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"},
    {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}],
}
open("variants_quad.gltf", "w").write(json.dumps(doc, indent=1) + "\n")
