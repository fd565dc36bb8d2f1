"""Writes tests/fixtures/onnx/*.onnx: tiny ONNX models whose interface differs from what
physdiff's denoiser and evaluator must have in exactly one way (a name, an element type, a fixed
size, a missing or extra tensor), for the test that each is refused at load with one line naming
the difference (tests/onnx_interface.rs). Needs `pip install onnx`; run from the repository root:

    python3 training/tools/onnx_interface_fixtures.py
"""

import os

import onnx
from onnx import TensorProto, helper

OUT = os.path.join("tests", "fixtures", "onnx")
F, C, E = 62, 15, 32
FLOAT, INT64, DOUBLE = TensorProto.FLOAT, TensorProto.INT64, TensorProto.DOUBLE


def t(name, ty, dims):
    return helper.make_tensor_value_info(name, ty, dims)


def save(name, inputs, outputs, nodes):
    graph = helper.make_graph(nodes, name, inputs, outputs)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", 20)])
    model.ir_version = 9
    onnx.checker.check_model(model)
    onnx.save(model, os.path.join(OUT, name + ".onnx"))


def denoiser(name, x=("x", FLOAT, ["batch", "length", F]), out=("x0", FLOAT, ["batch", "length", F]), extra=None, cast=False):
    inputs = [t(*x), t("t", INT64, ["batch"]), t("c", INT64, ["batch"]), t("mask", FLOAT, ["batch", "length"])]
    if extra:
        inputs.append(t(*extra))
    op = helper.make_node("Cast", [x[0]], [out[0]], to=out[1]) if cast else helper.make_node("Identity", [x[0]], [out[0]])
    save(name, inputs, [t(*out)], [op])


def evaluator(name, logits=("logits", FLOAT, ["batch", C]), embed=("embed", FLOAT, ["batch", E]), embed_type=FLOAT):
    inputs = [t("x", FLOAT, ["batch", "length", F]), t("mask", FLOAT, ["batch", "length"])]
    outs, nodes = [], []
    # logits/embed: the mean over frames of the first features (ReduceMean then Slice).
    nodes.append(helper.make_node("Constant", [], ["axes"], value=helper.make_tensor("a", INT64, [1], [1])))
    nodes.append(helper.make_node("ReduceMean", ["x", "axes"], ["m"], keepdims=0))
    for i, o in enumerate([logits, embed]):
        if o is None:
            continue
        n = o[2][-1]
        nodes.append(helper.make_node("Constant", [], [f"s{i}"], value=helper.make_tensor(f"s{i}", INT64, [1], [0])))
        nodes.append(helper.make_node("Constant", [], [f"e{i}"], value=helper.make_tensor(f"e{i}", INT64, [1], [n])))
        nodes.append(helper.make_node("Constant", [], [f"x{i}"], value=helper.make_tensor(f"x{i}", INT64, [1], [1])))
        if i == 1 and embed_type != FLOAT:
            nodes.append(helper.make_node("Slice", ["m", f"s{i}", f"e{i}", f"x{i}"], ["sliced"]))
            nodes.append(helper.make_node("Cast", ["sliced"], [o[0]], to=embed_type))
            outs.append(t(o[0], embed_type, o[2]))
        else:
            nodes.append(helper.make_node("Slice", ["m", f"s{i}", f"e{i}", f"x{i}"], [o[0]]))
            outs.append(t(*o))
    save(name, inputs, outs, nodes)


os.makedirs(OUT, exist_ok=True)
denoiser("denoiser-ok")
denoiser("denoiser-x-double", x=("x", DOUBLE, ["batch", "length", F]), cast=True)
denoiser("denoiser-61-features", x=("x", FLOAT, ["batch", "length", 61]), out=("x0", FLOAT, ["batch", "length", 61]))
denoiser("denoiser-fixed-batch", x=("x", FLOAT, [1, "length", F]), out=("x0", FLOAT, [1, "length", F]))
denoiser("denoiser-output-y", out=("y", FLOAT, ["batch", "length", F]))
denoiser("denoiser-extra-input", extra=("temperature", FLOAT, [1]))
evaluator("evaluator-ok")
evaluator("evaluator-10-classes", logits=("logits", FLOAT, ["batch", 10]))
evaluator("evaluator-no-embed", embed=None)
evaluator("evaluator-embed-int64", embed_type=INT64)
print("wrote", sorted(os.listdir(OUT)))
