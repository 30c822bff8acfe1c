"""The ``rotor-sim`` command line: short shells over functions that return data."""

from __future__ import annotations

import importlib.metadata
import platform

import typer

app = typer.Typer(
    name="rotor-sim",
    help="Rotor-blade load simulation with an embedded chordwise absorber.",
    no_args_is_help=True,
    add_completion=False,
)


def versions() -> dict[str, str]:
    """Versions of Python and of the libraries a result depends on (for reproducing figures)."""
    names = ["rotor-sim", "numpy", "scipy", "numba", "ros-jazzy-rclpy", "mcap", "rosbags"]
    found = {"python": platform.python_version()}
    for name in names:
        try:
            found[name] = importlib.metadata.version(name)
        except importlib.metadata.PackageNotFoundError:
            found[name] = "not installed"
    return found


@app.command("version")
def version_cli() -> None:
    """Print the versions of rotor-sim and of the libraries it depends on."""
    for name, value in versions().items():
        typer.echo(f"{name} {value}")


def main() -> None:
    """Console-script entry point."""
    app()


if __name__ == "__main__":
    main()
