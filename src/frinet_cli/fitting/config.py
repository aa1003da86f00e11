"""Every parameter of the fitting stage, in metres, as one typed dataclass recorded in each plan."""

from __future__ import annotations

from dataclasses import asdict, dataclass

from frinet_cli.errors import ConfigError


@dataclass(frozen=True)
class FitConfig:
    # Wall faces -> lines of the arrangement
    wall_top_margin_m: float = 0.25  # a face whose top stays this far below the walls' tops...
    furniture_inset_m: float = 0.25  # ...and that lies this far inside a network room...
    furniture_inside_fraction: float = 0.5  # ...over this fraction of its length in the rooms (itself this
    # fraction of the face at least) is furniture
    hidden_wall_min_m: float = 1.0  # a wall found only in the floor and ceiling it hides, this long (0: off)
    merge_angle_deg: float = 2.0  # faces this parallel...
    merge_offset_m: float = 0.03  # ...and this close, facing the same way, are one wall line
    extend_m: float = 0.6  # each face is extended this far at both ends: closes corners and door-sized gaps
    reach_m: float = 2.0  # beyond that, a wall line runs on to the first line it meets within this distance
    wall_reach_m: float = 4.0  # ...and one whose wall's other face was scanned too, within this distance
    max_faces: int = 600  # more faces than this (a whole floor): fitted in tiles of half as many faces...
    tile_margin_m: float = 4.0  # ...each with the walls this far around it and around the rooms it owns
    max_rooms: int = 16  # more network rooms than this (a floor of flats; a flat has up to 12): tiles too,
    tile_rooms: int = 6  # ...each with about this many network rooms' worth of faces
    max_crossings: int = 20_000  # an arrangement with more segment crossings is not built (it would take long)
    hidden_scanned_m: float = 0.35  # a hidden wall with a scanned face this close along half its length is that wall
    wall_thickness_min_m: float = 0.05  # two parallel faces this far apart...
    wall_thickness_max_m: float = 0.4  # ...up to this far...
    other_face_min_m: float = 0.5  # ...side by side over this length at least are the two faces of one wall
    on_line_m: float = 0.02  # a network edge this close to a wall line, all along, is on it
    overshoot_m: float = 0.05  # a line run on to another, or a supported edge, goes this far past: they cross
    wall_band_m: float = 0.01  # a cell boundary or room outline this close to a scanned face is on the wall
    # Network edges
    support_distance_m: float = 0.45  # a network edge is on a wall face in front of it up to this far...
    support_behind_m: float = 0.3  # ...or behind it up to this far (inside the wall's thickness)...
    support_angle_deg: float = 12.0  # ...at this angle at most...
    support_overlap: float = 0.5  # ...over this fraction of its length; otherwise the edge is kept as a line
    open_edge_shift_m: float = 3.0  # an unsupported edge moves up to this far onto the footprint's edge (0: off)...
    open_edge_min_shift_m: float = 0.5  # ...and no less than this far...
    open_edge_min_m: float = 1.0  # ...when it is at least this long
    view_edge_quorum: float = 0.5  # an open edge this fraction of the other views draw on one line is a line (0: off)
    view_edge_min_m: float = 1.0  # shorter open edges are the network's corner noise, not a wall's line
    view_edge_angle_deg: float = 3.0  # two views' edges this parallel...
    view_edge_offset_m: float = 0.5  # ...this close (narrower than a room)...
    view_edge_overlap: float = 0.5  # ...and overlapping over this fraction of the shorter are on one line
    tall_face_fraction: float = 0.6  # of the tallest face's height span: a face this tall stops an open edge's
    # move (a wall does; a partition or a sofa does not)
    open_edge_swept_overlap: float = 0.1  # an outward move that sweeps more of another network room is refused
    open_edge_trim: float = 0.15  # the fraction of an edge left out at each end: its corners lie on the walls
    # Cells
    min_footprint_fraction: float = 0.5  # a cell inside the building
    max_outside_fraction: float = 0.15  # a cell not inside, but with no more of it seen outside, is unknown
    enclosed_fraction: float = 0.5  # a cell this much enclosed by faces looking into it is inside too
    enclosure_rays: int = 16  # rays from a cell that measure its enclosure...
    enclosure_ray_m: float = 12.0  # ...each this long
    wall_cell_width_m: float = 0.3  # a cell thinner than this (2 area / perimeter) right behind a face is
    # the wall's own thickness, not a room
    void_width_m: float = 1.0  # on a floor fitted in tiles: a cell this thin between two faces' backs...
    void_max_free: float = 0.05  # ...with no more of it on seen floor is a gap between walls (width 0: off)
    grow_m: float = 1.0  # a network room takes in the uncovered cells up to its walls, within this distance
    assign_coverage: float = 0.3  # a cell belongs to the network room covering this much of it
    min_part_of_room: float = 0.25  # a connected part of a network room's cells proposes a room if it holds this much
    divide_min_m: float = 1.0  # a part that walls between rooms cut over this length is its pieces (0: off)
    # Hypotheses
    min_room_area_m2: float = 0.8
    min_room_width_m: float = 0.5  # 2 area / perimeter: about the width of a long room (a wall's thickness is less)
    strip_width_m: float = 0.7  # a room narrower than this (2 area / perimeter)...
    strip_min_free: float = 0.25  # ...needs this fraction of its floor seen
    min_support: float = 0.1  # a room with less of its outline on walls is not a room
    scan_room_min_support: float = 0.6  # a room the network did not see must be this enclosed by walls...
    scan_room_min_area_m2: float = 2.0  # ...this large...
    scan_room_min_width_m: float = 0.7  # ...and this wide (2 area / perimeter)
    # Off by default: on scans sparser than the test splits' (300 points a m²) it merged real rooms
    # (buildings benchmark, flats alone: room F1 91.6 -> 84.3); on for open-plan homes (predict --open-plan).
    open_plan: bool = False
    open_merge_max_wall: float = 0.5  # two chosen rooms whose shared boundary has a full-height wall or an
    # opening along less than this fraction of it are one room (0: off)...
    open_merge_gap_m: float = 0.35  # ...their outlines measured where within this of each other (a wall's
    # thickness: a stub's or a counter's lines leave such a gap)...
    open_merge_min_m: float = 1.0  # ...along this much of each outline at least (less: they only touch)
    open_wall_min_height_m: float = 1.5  # a face this tall divides rooms there (a counter's or a sofa's does not)
    # The footprint as the room, where the walls enclose nothing and the network found no room
    footprint_spike_m: float = 0.25  # half the width of the thinnest part that stays (the mask runs out along walls)
    footprint_snap_m: float = 0.35  # a face this close to an outline edge...
    footprint_snap_angle_deg: float = 5.0  # ...this parallel to it...
    footprint_snap_overlap: float = 0.3  # ...and along this fraction of it carries it
    footprint_wall_m: float = 0.06  # an outline edge this close to a face is on a wall (the mask's staircase)
    # Objective (m^2 and m^2 per metre / per corner)
    network_weight: float = 2.0  # each m^2 of agreement with the network's best room (mean over the views)...
    view_vote_iou: float = 0.5  # ...where another view's room counts only if it overlaps the hypothesis this much
    inner_wall_cost: float = 2.0  # each metre of scanned wall inside a room
    open_edge_cost: float = 1.25  # each metre of outline on no wall
    unseen_cost: float = 2.0  # each m^2 beyond the network's room that the scan did not see inside the building
    corner_cost: float = 0.05
    # Output
    simplify_m: float = 0.25  # edges shorter than this go, their neighbours kept on their lines
    simplify_kink_m: float = 0.03  # slivers and cracks narrower than twice this, and kinks this deep, go too
    simplify_parallel_deg: float = 5.0  # a short edge's neighbours this parallel make a jog, not a corner
    step_min_m: float = 0.01  # faces along an edge this far apart, one after the other, step it...
    step_max_m: float = 0.08  # ...up to this far (0: edges stay on the merged lines)...
    step_min_run_m: float = 0.2  # ...where each runs this long
    step_parallel_deg: float = 0.5  # a face this parallel to an edge can hold a piece of it
    step_side_by_side_m: float = 0.1  # faces at different offsets overlapping this much along an edge: no steps
    step_min_cover: float = 0.5  # the faces must run along this fraction of an edge for it to move
    junction_angle_deg: float = 10.0  # a wall square to the edge within this...
    junction_gap_min_m: float = 0.05  # ...whose faces start this far behind the edge...
    junction_gap_max_m: float = 0.45  # ...up to this far...
    junction_min_length_m: float = 0.2  # ...and run at least this far away from it joins the edge's wall there...
    junction_reach_m: float = 0.35  # ...and explains a step this close to it
    junction_wall_m: float = 0.35  # two such faces this close are the two sides of one wall
    time_limit_s: float = 5.0  # past this the network's rooms are kept, with a warning

    def validate(self) -> FitConfig:
        for name, value in asdict(self).items():
            if not (isinstance(value, int | float) and value >= 0):
                raise ConfigError(f"fitting parameter {name} must be a non-negative number, got {value!r}")
        fractions = (self.min_support, self.view_vote_iou, self.view_edge_quorum, self.strip_min_free,
                     self.open_merge_max_wall)
        if not 0 < self.assign_coverage <= 1 or not all(0 <= f <= 1 for f in fractions):
            raise ConfigError("fitting coverage must lie in (0, 1], support, vote and quorum fractions in [0, 1]")
        if self.enclosure_rays < 1 or self.open_edge_trim >= 0.5:
            raise ConfigError("fitting needs enclosure_rays >= 1 and open_edge_trim below 0.5")
        return self

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class ImageEvidenceConfig:
    """How wall faces are found in the model's input images (inputs without a point cloud), in pixels."""

    wall_density: float = 0.35  # a pixel this fraction of the densest (the percentile below) is a wall's...
    wall_density_percentile: float = 99.5
    min_wall_density: float = 0.1  # ...and never one below this density
    footprint_closing: int = 3  # closing iterations that join the walls and the floor into the footprint
    inlier_px: float = 0.8  # a wall pixel this close to a RANSAC line supports it
    band_px: float = 2.5  # a wall's pixels lie this close to its line: both faces of a thin wall, and their spread
    max_gap_px: float = 3.0  # a line's run of pixels is cut where they stop for longer
    min_run_px: float = 8.0  # a run shorter than this is no wall
    min_pixels: int = 10  # ...nor one with fewer pixels
    max_lines: int = 120
    max_attempts: int = 400  # RANSAC rounds, each drawing ``pairs`` pairs of pixels...
    pairs: int = 256
    pair_radius_px: float = 30.0  # ...the second within this of the first, so that short walls are found too
    max_wall_pixels: int = 8000  # the densest are kept: a noisy image must not make the search quadratic
    time_limit_s: float = 1.0  # the search stops after this long with the lines it has
    free_probe_px: tuple[float, ...] = (1.5, 2.5, 3.5)  # beyond the band's edge: a face where free space is seen
    free_probe_fraction: float = 0.3  # ...on this fraction of the probes
