"""Generated protobuf modules for the SSL wire formats (regenerate with generate.sh; do not edit *_pb2.*)."""
