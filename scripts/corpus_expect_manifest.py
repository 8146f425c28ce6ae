"""Writes tests/corpus.toml (on stdout) for scripts/corpus-expect, from what Blender and the
Khronos glTF Validator said of each corpus file:

    python3 scripts/corpus_expect_manifest.py BLENDER.json VALIDATOR.json SHARE_DIR

A file loads (with Blender's triangle count less its zero-area triangles, which the loader
skips, and the bounds of the rest) where Blender imports it with triangles of non-zero area
and, for glTF, the validator finds no error that makes the issue's loader refuse; otherwise
it is refused. RULES names the files where the issue's loader differs from Blender, and the
part of the refusal message the test looks for; "" accepts any one-line refusal (formats
whose wording is the reader's own to choose).
"""

import json
import os
import sys
import textwrap

blender = json.load(open(sys.argv[1]))
validator = json.load(open(sys.argv[2]))
share = sys.argv[3]

# Validator errors that mean a broken file the loader refuses: a schema error, a
# missing or short buffer, an index out of range, a node loop, an unresolved reference, a
# glTF version other than 2. Other errors (non-unit normals, accessor min/max that do not
# match, a material without the tangents or texture coordinates it needs) are not about the
# triangles: those files load.
REFUSING_CODES = {
    "TYPE_MISMATCH", "UNDEFINED_PROPERTY", "INVALID_INDEX", "UNRESOLVED_REFERENCE",
    "UNKNOWN_ASSET_MAJOR_VERSION", "GLB_INVALID_VERSION", "IO_ERROR", "BUFFER_VIEW_TOO_LONG",
    "ACCESSOR_TOO_LONG", "ACCESSOR_INDEX_OOB", "NODE_LOOP", "ACCESSOR_INVALID_FLOAT",
    "INVALID_JSON", "GLB_CHUNK_TOO_BIG", "GLB_LENGTH_MISMATCH",
}

M = "assimp/models/"
RULES = {
    M + "OBJ/box_UTF16BE.obj": (
        "not a mesh format obscurance recognises",
        "UTF-16 text: Blender reads its bytes as 12 triangles, all of zero area; the loader "
        "does not take UTF-16 for OBJ and refuses the file by content",
    ),
    M + "OBJ/number_formats.obj": (
        "",
        "Blender reads `3.1+e2` as 3.1 and gets one zero-area triangle: no usable triangle "
        "either way (the loader may also refuse the malformed number, naming the line)",
    ),
    M + "invalid/malformed.obj": (
        "malformed OBJ: face index",
        "`f 4 12 2 1` (line 23) indexes vertex 12 of 8, `f 0 7 8 5` (line 28) vertex 0: "
        "Blender drops those faces (7 triangles); the loader refuses a bad index naming its "
        "line, as for PLY and glTF",
    ),
    M + "PLY/issue623.ply": (
        "PLY `vertex` 0 (from 0), property `vertex_indices`",
        "the vertex element declares a list its lines do not hold (Blender: IndexError)",
    ),
    M + "PLY/pond.0.ply": (
        "PLY file too short: the header (line 3) declares 70051 `vertex` elements",
        "the body is 69 bytes short of the vertex count (Blender: struct.error)",
    ),
    M + "glTF2/draco/2CylinderEngine.gltf": (
        "KHR_draco_mesh_compression",
        "Draco in extensionsRequired: the loader refuses it naming the extension (Debian's "
        "Blender lacks its Draco library and fails too)",
    ),
    M + "glTF2/BoxTextured-glTF-techniqueWebGL/BoxTextured.gltf": (
        "KHR_technique_webgl",
        "an unsupported extension in extensionsRequired (Blender refuses it too; the "
        "validator does not check extensions it does not know)",
    ),
    M + "glTF2/wrongTypes/badUint.gltf": (
        "",
        "a schema error (a texture index of -1, validator INVALID_INDEX): the loader refuses "
        "schema errors naming the JSON path; Blender ignores the bad texture and loads 12 "
        "triangles",
    ),
}

# Files that load with bounds other than Blender's, the bounds, and why.
BOUNDS = {
    M + "glTF2/simple_skin/simple_skin.gltf": (
        [0.0, 0.0, 0.0],
        [1.0, 2.0, 0.0],
        "a skin: the loader takes the bind pose (the positions as given, the POSITION "
        "accessor's min and max, which the validator checks against the data); Blender shows "
        "the joints' rest pose, which these inverse bind matrices shift by -0.5 in x",
    ),
}

# The refusal Blender's empty results get: the loader's shared check or its empty-file check.
NO_TRIANGLES = "triangles"


def toml_string(s):
    return json.dumps(s, ensure_ascii=False)


def floats(v):
    return "[" + ", ".join(repr(round(x, 7) + 0.0) for x in v) + "]"


out = [
    "# The expected outcome of loading each file of the third-party corpus (scripts/corpus:",
    "# Debian's assimp-testmodels and glmark2-data), for tests/corpus.rs. Written by",
    "# scripts/corpus-expect from Blender 3.4's importers (triangles after triangulation and",
    "# world-space bounds; glTF bounds in glTF's Y-up axes) and the Khronos glTF Validator; do",
    "# not edit by hand. Paths are relative to the corpus's usr/share.",
    "#",
    "# triangles: Blender's count less its zero-area triangles (the loader skips and counts",
    "# degenerate triangles); min, max: the bounds of the rest. refuse: part of the one-line",
    "# message (\"\" for any). A comment above an entry gives the rule where the loader",
    "# differs from Blender, or the validator's errors it loads despite.",
    "",
]
for rel in sorted(blender):
    b = blender[rel]
    v = validator.get(rel)
    notes = []
    entry = [f"path = {toml_string(rel)}"]
    refuse = None
    if rel in RULES:
        refuse, note = RULES[rel]
        notes.append(note)
    elif "error" in b:
        refuse = ""
        notes.append(f"Blender refuses it: {b['error']}")
        if v and v["errors"] > 0:
            notes.append("validator: " + ", ".join(sorted(v["codes"])))
        if os.path.getsize(os.path.join(share, rel)) == 0:
            refuse = "empty file (0 bytes)"
    elif v and set(v["codes"]) & REFUSING_CODES:
        refuse = ""
        notes.append("validator: " + ", ".join(sorted(set(v["codes"]) & REFUSING_CODES)))
    elif b["triangles"] == b["zero_area"]:
        refuse = NO_TRIANGLES
        if os.path.getsize(os.path.join(share, rel)) == 0:
            refuse = "empty file (0 bytes)"
        elif b["triangles"] > 0:
            notes.append(f"Blender: {b['triangles']} triangles, all of zero area")
        else:
            notes.append("Blender: no triangles (points, lines or nothing)")
    else:
        if b["zero_area"]:
            notes.append(
                f"Blender keeps {b['zero_area']} zero-area triangles of {b['triangles']}"
            )
        if v and v["errors"] > 0:
            notes.append(
                "validator errors not about the triangles: " + ", ".join(sorted(v["codes"]))
            )
    if refuse is not None:
        entry.append(f"refuse = {toml_string(refuse)}")
    elif rel in BOUNDS:
        lo, hi, note = BOUNDS[rel]
        notes.append(note)
        entry.append(f"triangles = {b['triangles'] - b['zero_area']}")
        entry.append(f"min = {floats(lo)}")
        entry.append(f"max = {floats(hi)}")
    else:
        entry.append(f"triangles = {b['triangles'] - b['zero_area']}")
        entry.append(f"min = {floats(b['min'])}")
        entry.append(f"max = {floats(b['max'])}")
    for n in notes:
        out.extend(textwrap.wrap(n, 96, initial_indent="# ", subsequent_indent="#   "))
    out.append("[[file]]")
    out.extend(entry)
    out.append("")
print("\n".join(out).rstrip("\n"))
