"""What a validated robot keeps of the URDF it was read from: the joints' names and the warnings."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Source:
    """The URDF file of a robot, the URDF name of each moving joint, the warnings of the load.

    names: (C name, URDF name) of every moving joint in the order of q; the C name is the joint's
    ``name`` in the validated data, the URDF name is what every message and listing shows.
    warnings: one line per link accepted as given although it is not physical, "link 'x' (line
    n): reason" (messages put the URDF file in front). links: which URDF links make each body.
    """

    urdf: str
    names: tuple[tuple[str, str], ...]
    warnings: tuple[str, ...] = ()
    links: tuple[tuple[str, tuple[str, ...]], ...] = ()  # per moving joint's C name: the links of its body

    def body_links(self, c_name: str) -> tuple[str, ...]:
        """The URDF links merged into the body of a moving joint: its child link, then those fixed to it
        that carry mass."""
        return dict(self.links).get(c_name, ())

    def urdf_name(self, c_name: str) -> str:
        """The URDF name of a moving joint given its C name (the C name if it has none)."""
        return dict(self.names).get(c_name, c_name)

    @property
    def renamed(self) -> tuple[tuple[str, str], ...]:
        """The (C name, URDF name) pairs that differ: URDF names that are not C identifiers."""
        return tuple((c, u) for c, u in self.names if c != u)
