# Environment for running toolcog (sourced by the scripts): headless Vulkan needs a runtime dir.
if [ -z "${XDG_RUNTIME_DIR:-}" ] || [ ! -d "${XDG_RUNTIME_DIR}" ]; then
  export XDG_RUNTIME_DIR="/tmp/toolcog-runtime-$(id -u)"
  mkdir -p "$XDG_RUNTIME_DIR"
  chmod 700 "$XDG_RUNTIME_DIR"
fi
export OMP_NUM_THREADS="${OMP_NUM_THREADS:-1}"
