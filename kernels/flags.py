"""The MD kernels' error flags: an int32 array the kernels write and the host checks at
samples (a kernel cannot raise). One place for each flag's index, meaning and message.

* ``NEIGHBOR_OVERFLOW``: the largest neighbour count asked for when a list row is full;
* ``BRIDGE_OVERFLOW``: the largest bridge count asked for when the bridge table is full
  (where the table is written: at a list rebuild or a read-out; between rebuilds the
  list slots hold any number);
* ``BRIDGE_LOST``: bridge rows (two per bridge) whose partner is not in the rebuilt
  neighbour list (never, while the skin criterion holds);
* ``EVENT_OVERFLOW``: the pair events asked for in one step (the well law's at d_c, the
  pairs owed missed work) or the contacts listed at its end, when the list (6 slots per
  particle, `wetmd.md.engine.PAIRS_PER_PARTICLE`) is full.
"""

NEIGHBOR_OVERFLOW, BRIDGE_OVERFLOW, BRIDGE_LOST, EVENT_OVERFLOW = range(4)
FLAG_COUNT = 4


def flag_error(flags, where: str, md: dict, list_radius: float) -> str | None:
    """The message of the first raised flag of `flags` (the host copy), or None: what went
    wrong `where`, and the scene key (`md`: the scene's md section) that fixes it."""
    if flags[NEIGHBOR_OVERFLOW]:
        return (f"neighbour list overflow {where}: a particle has {flags[NEIGHBOR_OVERFLOW]} neighbours within "
                f"{list_radius:.3g}, md.max_neighbors = {md['max_neighbors']}; raise md.max_neighbors "
                f"to at least {flags[NEIGHBOR_OVERFLOW]}")
    if flags[BRIDGE_OVERFLOW]:
        return (f"bridge table overflow {where}: a particle has {flags[BRIDGE_OVERFLOW]} bridges, md.max_bridges = "
                f"{md['max_bridges']}; raise md.max_bridges to at least {flags[BRIDGE_OVERFLOW]}")
    if flags[BRIDGE_LOST]:
        return (f"{(flags[BRIDGE_LOST] + 1) // 2} bridge(s) left the neighbour list unseen {where}: particles "
                "moved too far in one step; lower md.dt")
    if flags[EVENT_OVERFLOW]:
        return (f"{md['force_law']} law: {flags[EVENT_OVERFLOW]} pair events or contacts in one step {where}, more "
                "than their lists hold (6 per particle); lower md.dt")
    return None
