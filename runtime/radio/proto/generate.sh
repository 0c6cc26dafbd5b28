#!/usr/bin/env bash
# Regenerate the checked-in *_pb2.py / *_pb2.pyi from the .proto files in this directory.
# Needs grpcio-tools (pip install grpcio-tools); run from anywhere.
# The generated modules import each other as siblings (``import x_pb2``); they are rewritten to
# package-relative imports (``from . import x_pb2``) so they work as runtime.radio.proto.*.
set -euo pipefail
cd "$(dirname "$0")"
rm -f ./*_pb2.py ./*_pb2.pyi
python -m grpc_tools.protoc -I. --python_out=. --pyi_out=. ./*.proto
for f in ./*_pb2.py ./*_pb2.pyi; do
  sed -i -E \
    -e 's/^import ([A-Za-z0-9_]+_pb2) as /from . import \1 as /' \
    -e 's/^from ([A-Za-z0-9_]+_pb2) import /from .\1 import /' \
    "$f"
done
python -m grpc_tools.protoc --version
