#!/usr/bin/env python3
"""Dynamic int8 quantization of a pointmap graph's linear layers (ONNX Runtime's
quantize_dynamic: MatMul and Gemm weights to int8, activations quantized at run time), for
the loader's `--pointmap-model`/`--pointmap-decoder`; the inputs and outputs stay float32.

    python3 tools/quantize_onnx.py IN.onnx OUT.onnx
"""

import argparse
import os
import time

from onnxruntime.quantization import QuantType, quantize_dynamic


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("input")
    parser.add_argument("output")
    a = parser.parse_args()
    started = time.perf_counter()
    quantize_dynamic(a.input, a.output, weight_type=QuantType.QInt8, op_types_to_quantize=["MatMul", "Gemm"],
                     use_external_data_format=os.path.getsize(a.input) > 1.8e9)
    print(f"{a.output}: {os.path.getsize(a.output) / 1e9:.2f} GB in {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
