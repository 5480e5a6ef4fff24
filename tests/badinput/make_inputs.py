#!/usr/bin/env python3
"""Writes the malformed inputs of the `badinput` ctest suite (tests/badinput/CMakeLists.txt).

    make_inputs.py EXTERNAL_DIR REPO_DIR OUT_DIR

Each input is a small, precise corruption of a real file (the third-party meshes and Live Link
Face takes in EXTERNAL_DIR, the project's own specs and expression files), so a test fails only
for the defect it names. Beside them, OUT_DIR/prev/ holds folders and files that stand for earlier
results: every case aims its output at one of them, and the test checks that it stays byte for
byte as it was. Inputs derived from an absent external file are not written (the CMake list
registers those cases only when the file exists).
"""
import os
import sys

external, repo, out = sys.argv[1:4]
inp = os.path.join(out, "in")
prev = os.path.join(out, "prev")
os.makedirs(inp, exist_ok=True)


def write(name, data):
    path = os.path.join(inp, name)
    mode = "wb" if isinstance(data, bytes) else "w"
    with open(path, mode) as f:
        f.write(data)
    return path


def read_external(name):
    path = os.path.join(external, name)
    if not os.path.exists(path):
        return None
    with open(path, "rb") as f:
        return f.read()


def replace_once(data, old, new):
    assert old in data, (old, "not found")
    return data.replace(old, new, 1)


# ---- earlier results that must survive every failed run ---------------------------------------
for name in ("simulate", "head", "animate", "eval"):
    d = os.path.join(prev, name)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, "summary.json"), "w") as f:
        f.write('{"converged": true, "note": "an earlier run: must stay byte for byte"}\n')
    with open(os.path.join(d, "deformed.vtu"), "wb") as f:
        f.write(bytes(range(256)) * 16)
os.makedirs(prev, exist_ok=True)
with open(os.path.join(prev, "results.h5"), "wb") as f:  # an earlier sweep's file (opaque bytes)
    f.write(b"\x89HDF\r\n\x1a\n" + bytes(range(256)) * 64)
with open(os.path.join(prev, "rig.sdrig"), "wb") as f:
    f.write(b"earlier rig export\n")

# ---- meshes (each read by a mesh scene with the same boundary conditions) -------------------
SCENE = """# badinput: {why}
kind = "mesh"
[mesh]
file = "{mesh}"
[sets.low]
axis = "z"
max = {zmax}
[material]
youngs_kpa = 10.0
poisson = 0.3
[[dirichlet]]
set = "low"
displacement = [0.0, 0.0, 0.0]
"""


def mesh_case(name, data, why, zmax="1e-9"):
    if data is None:
        return
    path = write(name, data)
    write(os.path.splitext(name)[0] + ".toml", SCENE.format(why=why, mesh=path, zmax=zmax))


v41b = read_external("opensn_inclusions_v41_binary.msh")
if v41b is not None:
    mesh_case("gmsh41_binary_truncated.msh", v41b[: len(v41b) * 3 // 5],
              "the real binary Gmsh 4.1 file cut at 60 % (inside $Elements)")
    mesh_case("gmsh41_binary_no_endnodes.msh", replace_once(v41b, b"$EndNodes", b"$EndNodez"),
              "the real binary Gmsh 4.1 file with $EndNodes misspelt")
v41a = read_external("opensn_inclusions_v41_ascii.msh")
if v41a is not None:
    # The first node coordinate line of the first entity block becomes nan.
    head, _, tail = v41a.partition(b"$Nodes\n")
    lines = tail.split(b"\n")
    # lines[0] = summary, lines[1] = entity block header, then tags, then coordinates.
    n_in_block = int(lines[1].split()[3])
    lines[2 + n_in_block] = b"nan 0 0"
    mesh_case("gmsh41_ascii_nan.msh", head + b"$Nodes\n" + b"\n".join(lines),
              "the real Gmsh 4.1 ASCII file with a nan coordinate")
    mesh_case("gmsh41_ascii_version.msh", replace_once(v41a, b"4.1 0 8", b"5.0 0 8"),
              "the real Gmsh file claiming format version 5.0")
v22 = read_external("opensn_inclusions_v22_ascii.msh")
if v22 is not None:
    head, _, tail = v22.partition(b"$Elements\n")
    elements, _, rest = tail.partition(b"$EndElements\n")
    lines = elements.split(b"\n")
    # The last element (a tetrahedron in this file) names a node that does not exist.
    last = lines[-2].split()
    assert last[1] == b"4", lines[-2]
    last[-1] = b"99999999"
    lines[-2] = b" ".join(last)
    mesh_case("gmsh22_node_out_of_range.msh",
              head + b"$Elements\n" + b"\n".join(lines) + b"$EndElements\n" + rest,
              "the real Gmsh 2.2 file with an element naming node 99999999")
lzma = read_external("opensn_gmsh_all_tets_lzma_appended.vtu")
if lzma is not None:
    at = lzma.index(b'<AppendedData encoding="raw">') + 64 + 200
    corrupt = bytearray(lzma)
    for k in range(at, at + 32):
        corrupt[k] ^= 0x5A
    mesh_case("vtu_lzma_corrupt_block.vtu", bytes(corrupt),
              "the real LZMA-compressed appended VTU with 32 bytes of its data flipped")
    mesh_case("vtu_lzma_truncated.vtu", lzma[: len(lzma) // 2],
              "the real LZMA-compressed appended VTU cut in half")
zlib = read_external("simfempy_mesh_tets_zlib_base64.vtu")
if zlib is not None:
    # A character outside the base64 alphabet inside the first inline DataArray.
    at = zlib.index(b'format="binary"')
    at = zlib.index(b">", at) + 40
    mesh_case("vtu_zlib_bad_base64.vtu", zlib[:at] + b"!" + zlib[at + 1:],
              "the real zlib base64 VTU with a '!' inside its base64 text")
mesh_case("gmsh22_no_tets.msh", """$MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
3
1 0 0 0
2 1 0 0
3 0 1 0
$EndNodes
$Elements
1
1 2 2 1 1 1 2 3
$EndElements
""", "a Gmsh 2.2 file with one triangle and no tetrahedron")

# ---- head scenes ------------------------------------------------------------------------------
HEAD = """# badinput: {why}
kind = "head"
{top}
[head]
model = "{model}"
{level}
{tables}
"""


def head_scene(name, why, top='weights = "jawOpen=0.5"', tables="", model="template", level="level = 2\nlayers = 1"):
    write(name + ".toml", HEAD.format(why=why, top=top, tables=tables, model=model, level=level))


head_scene("scene_unknown_shape", "a weight for a shape ARKit does not have",
           top='weights = "mouthSmileLeft=1, mouthGrin=0.5"')
head_scene("scene_weight_range", "a blendshape weight above 1", top='weights = "jawOpen=1.5"')
head_scene("scene_level_range", "a template level outside its range", level="level = 11")
head_scene("scene_unknown_effect", "an effect that is not registered",
           top='effects = ["elasticity", "muscles", "jaw", "gravitation"]\nweights = "jawOpen=0.5"')
head_scene("scene_fat_poisson", "fat Poisson ratio 0.5 (incompressible is outside the range)",
           tables="[materials.fat]\npoisson = 0.5")
head_scene("scene_syntax", "a TOML syntax error (an unclosed string)", top='weights = "jawOpen=0.5')
head_scene("scene_missing_model", "a model folder that has no model.h5",
           model=os.path.join(inp, "no_such_model"), level="")

# ---- model folders (a head scene with model = FOLDER) -----------------------------------------
bad_model = os.path.join(inp, "model_truncated")
os.makedirs(bad_model, exist_ok=True)
with open(os.path.join(bad_model, "model.h5"), "wb") as f:  # an HDF5 signature, then nothing usable
    f.write(b"\x89HDF\r\n\x1a\n" + b"\0" * 512)
head_scene("scene_corrupt_model", "a model folder whose model.h5 is not a readable HDF5 file",
           model=bad_model, level="")

# ---- sweep specs and expression sequences ------------------------------------------------------
SPEC = """# badinput: {why}
name = "bad"
[identities]
template = true
[resolution]
level = 2
layers = 1
{expr}
"""
take = read_external("MySlate_3_Jason_Millers_iPhone.csv")
if take is not None:
    rows = take.decode().split("\n")
    header = rows[0].split(",")
    jaw = header.index("JawOpen")
    cells = rows[3].split(",")
    cells[jaw] = "0.3x"
    write("take_non_numeric.csv", "\n".join(rows[:3] + [",".join(cells)] + rows[4:10]) + "\n")
    header_bad = list(header)
    header_bad[jaw] = "JawOpening"
    write("take_unknown_column.csv", "\n".join([",".join(header_bad)] + rows[1:10]) + "\n")
    drop = {jaw, header.index("EyeBlinkLeft")}  # a take without the JawOpen and EyeBlinkLeft columns
    write("take_missing_column.csv", "\n".join(",".join(c for k, c in enumerate(r.split(",")) if k not in drop)
                                               for r in rows[:10]) + "\n")
    short = rows[5].split(",")[:20]
    write("take_short_row.csv", "\n".join(rows[:5] + [",".join(short)] + rows[6:10]) + "\n")
    for csv, why in [("take_non_numeric.csv", "a Live Link Face take with '0.3x' in JawOpen on line 4"),
                     ("take_unknown_column.csv", "a take whose JawOpen column is named JawOpening"),
                     ("take_short_row.csv", "a take whose line 6 has 20 of 63 cells"),
                     ("take_missing_column.csv", "a take without the JawOpen and EyeBlinkLeft columns")]:
        write("spec_" + os.path.splitext(csv)[0] + ".toml",
              SPEC.format(why=why, expr='[[expressions]]\nkind = "csv"\nfile = "{}"'.format(os.path.join(inp, csv))))
    write("scene_sequence_non_numeric.toml", HEAD.format(
        why="a head scene whose [sequence] take has '0.3x' in JawOpen on line 4", top="", model="template",
        level="level = 2\nlayers = 1", tables='[sequence]\nfile = "{}"'.format(os.path.join(inp, "take_non_numeric.csv"))))
    write("scene_sequence_missing_column.toml", HEAD.format(
        why="a head scene whose [sequence] take has no JawOpen or EyeBlinkLeft column", top="", model="template",
        level="level = 2\nlayers = 1", tables='[sequence]\nfile = "{}"'.format(os.path.join(inp, "take_missing_column.csv"))))
    write("scene_sequence_missing_shapes_value.toml", HEAD.format(
        why="a [sequence] whose missing_shapes is neither error nor zero", top="", model="template",
        level="level = 2\nlayers = 1",
        tables='[sequence]\nfile = "{}"\nmissing_shapes = "hold"'.format(os.path.join(inp, "take_missing_column.csv"))))
head_scene("scene_sequence_keys_order", "keys of a [sequence] whose times do not increase", top="",
           tables='[sequence]\nfps = 30\nkeys = [ { time = 0.5, weights = "" }, { time = 0.2, weights = "jawOpen=1" } ]')
head_scene("scene_sequence_and_weights", "a scene with both weights and a [sequence]",
           tables='[sequence]\nfps = 30\nkeys = [ { time = 0.0, weights = "" } ]')
write("spec_missing_csv.toml", SPEC.format(
    why="a csv expression list whose file does not exist",
    expr='[[expressions]]\nkind = "csv"\nfile = "{}"'.format(os.path.join(inp, "no_such_take.csv"))))
write("spec_syntax.toml", SPEC.format(why="a TOML syntax error", expr="[[expressions]\nkind = 'neutral'"))
write("spec_negative_stride.toml", SPEC.format(
    why="a csv stride of 0", expr='[[expressions]]\nkind = "csv"\nfile = "{}"\nstride = 0'.format(
        os.path.join(repo, "inputs", "expressions", "smile-blink.csv"))))
write("spec_neutral.toml", SPEC.format(why="(valid) a neutral expression: the results file is the bad part",
                                       expr='[[expressions]]\nkind = "neutral"'))
with open(os.path.join(inp, "results_not_hdf5.h5"), "wb") as f:
    f.write(b"this is not an HDF5 file\n" * 10)

# ---- inference-library model files --------------------------------------------------------------
with open(os.path.join(inp, "model_wrong_magic.sdm"), "wb") as f:
    f.write(b"NOTASDM\0" + bytes(120))
with open(os.path.join(inp, "model_empty.sdm"), "wb") as f:
    pass
with open(os.path.join(inp, "rig_wrong_magic.sdrig"), "wb") as f:
    f.write(b"NOTARIG\0" + bytes(120))

# ---- training configuration ---------------------------------------------------------------------
write("train_syntax.toml", "# badinput: a TOML syntax error in a training config\n[train]\nepochs = = 3\n")
os.makedirs(os.path.join(prev, "train"), exist_ok=True)
with open(os.path.join(prev, "train", "summary.json"), "w") as f:
    f.write('{"note": "an earlier training run: must stay byte for byte"}\n')
