# Source me: the repository's .venv as a ROS 2 environment (its console scripts and ros2 CLI on PATH, and
# its ament index, where the ROS wheels put share/ament_index, on AMENT_PREFIX_PATH so that `ros2 interface
# show` and `ros2 pkg list` find the message packages). Does nothing to a shell with a sourced ROS install.
_shems_venv="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/.venv"
if [ -z "${ROS_DISTRO:-}" ] && [ -d "$_shems_venv" ]; then
  case ":$PATH:" in *":$_shems_venv/bin:"*) ;; *) export PATH="$_shems_venv/bin:$PATH" ;; esac
  case ":${AMENT_PREFIX_PATH:-}:" in
    *":$_shems_venv:"*) ;;
    *) export AMENT_PREFIX_PATH="$_shems_venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}" ;;
  esac
fi
unset _shems_venv
