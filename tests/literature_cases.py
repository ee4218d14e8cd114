"""Literature corpus: formations from published papers, each with the property its source states.

One entry per spec in ``tests/literature/``: the citation, where in the source, the stated
claim, the properties that claim implies as hetform fields (checked by
``tests/integration/test_literature.py``) and how the formation was encoded. Keys of ``properties``:

* ``class``, ``generically_rigid``, ``infinitesimally_rigid``, ``minimal``: ``rigidity.*``
* ``nontrivial_motions``: ``required_rank - rank`` at the target shape
* ``persistent``, ``constraint_consistent``, ``structure``, ``dof``: ``persistence.*``
* ``merge_cases``: agent -> case of the merge step where that agent joins
* ``realization_continuum``: ``realization.continuum`` (the constraints have a continuum of shapes)

Figures of the seed paper are not in its LaTeX source, so its graphs are encoded from the
captions, equations and text; where a source states a theorem rather than a drawn example,
the formation is a small instance built for it (said in ``reason``).
"""

from __future__ import annotations

CITATIONS: dict[str, str] = {
    "chen": "J. Chen, B. Jayawardhana, H. Garcia de Marina, 'Scaling up the formation of agents with "
    "heterogeneous sensing: mixed distance and bearing-only' (seed paper, "
    "../shared/paper/heterogeneous-sensing-formation.tex)",
    "sw": "B. Servatius, W. Whiteley, 'Constraining plane configurations in computer-aided design: "
    "combinatorics of directions and lengths', SIAM J. Discrete Math. 12(1):136-153, 1999",
    "hendrickx": "J. M. Hendrickx, B. D. O. Anderson, J.-C. Delvenne, V. D. Blondel, 'Directed graphs "
    "for the analysis of rigidity and persistence in autonomous agent systems', Int. J. "
    "Robust Nonlinear Control 17(10-11):960-981, 2007",
    "yu": "C. Yu, B. D. O. Anderson, S. Dasgupta, B. Fidan, 'Control of minimally persistent "
    "formations in the plane', SIAM J. Control Optim. 48(1):206-233, 2009; T. H. Summers, C. "
    "Yu, S. Dasgupta, B. D. O. Anderson, 'Control of minimally persistent "
    "leader-remote-follower and coleader formations in the plane', IEEE TAC 56(12):2778-2792, "
    "2011",
    "eren": "T. Eren, 'Formation shape control based on bearing rigidity', Int. J. Control "
    "85(9):1361-1379, 2012",
    "zhao": "S. Zhao, D. Zelazo, 'Bearing rigidity and almost global bearing-only formation "
    "stabilization', IEEE TAC 61(5):1255-1268, 2016",
    "lff": "M. H. Trinh, S. Zhao, Z. Sun, D. Zelazo, B. D. O. Anderson, H.-S. Ahn, 'Bearing-based "
    "formation control of a group of agents with leader-first follower structure', IEEE TAC "
    "64(2):598-613, 2019",
    "pyrigi": "PyRigi (github.com/PyRigi/PyRigi): pyrigi/frameworkDB.py realizations asserted in "
    "test/framework/rigidity/test_infinitesimal.py (test_is_inf_rigid, "
    "test_is_inf_flexible, test_is_min_inf_rigid, test_inf_flexes)",
    "dixon": "A. C. Dixon, 'On certain deformable frameworks', Messenger of Mathematics 29:1-21, 1899 "
    "(K3,3 with its parts on two perpendicular lines is continuously deformable)",
    "bolker": "E. D. Bolker, B. Roth, 'When is a bipartite graph a rigid framework?', Pacific J. "
    "Math. 90(1):27-44, 1980",
    "whiteley": "W. Whiteley, 'Some matroids from discrete applied geometry', Contemp. Math. "
    "197:171-311, 1996 (triangular prism: infinitesimally flexible iff the three lines "
    "joining the triangles are concurrent, parallel included)",
    "tay": "T.-S. Tay, W. Whiteley, 'Generating isostatic frameworks', Structural Topology 11:21-69, "
    "1985 (vertex addition: the new vertex must not be collinear with its two neighbours)",
}

CASES: list[dict[str, object]] = [
    {
        "file": "chen-sec5-six-agents.yaml",
        "source": "chen",
        "where": "Section V (simulation setup, Fig. 6 graphs), constraints as printed",
        "stated": "The six-agent formation built by the merges of Section V is minimally "
        "heterogeneous persistent (2n-2 = 10 edges, rigid); R3 and R5 keep one constraint "
        "each (one DOF: two co-leaders, Sec. III-B); R4 joins via the leader R3 (Prop. 2), "
        "R6 unilaterally (Prop. 3), R5 via the co-leader R4 (Prop. 1).",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "two-coleaders",
            "dof": {"R1": 0, "R2": 0, "R3": 1, "R4": 0, "R5": 1, "R6": 0},
            "merge_cases": {
                "R4": "interconnection-leader",
                "R6": "unilateral",
                "R5": "interconnection-coleader",
            },
        },
        "reason": "the paper's worked example; the first merge (R3) is computed with Prop. 1 in the "
        "paper but has no edge out of R3, which hetform classifies receive-only "
        "(docs/theory.md 0.4), so it is not asserted",
    },
    {
        "file": "chen-fig6a-four-agents.yaml",
        "source": "chen",
        "where": "Section V, Fig. 6(a): first merging case (R3 and R4 join the two-agent core)",
        "stated": "After the first merging case the four-agent formation is minimally heterogeneous "
        "persistent; R4 joins through R3, which has two DOF at that point (Prop. 2); R3 and "
        "R4 then keep one constraint each.",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "two-coleaders",
            "dof": {"R1": 0, "R2": 0, "R3": 1, "R4": 1},
            "merge_cases": {"R4": "interconnection-leader"},
        },
        "reason": "intermediate formation of the worked example, constraints as printed",
    },
    {
        "file": "chen-sec5-core-two-agents.yaml",
        "source": "chen",
        "where": "Section V (2-agent core R1-R2) and Sec. IV-B (co-leaders R1, R2 linked)",
        "stated": "A distance agent and a bearing agent measuring each other (d12 = 5, g21 = [1,0]) "
        "form a rigid heterogeneous core, 2 = 2n-2 constraints, each agent with one DOF "
        "(two co-leaders).",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "two-coleaders",
            "dof": {"R1": 1, "R2": 1},
        },
        "reason": "smallest heterogeneous rigid formation",
    },
    {
        "file": "chen-fig2b-not-consistent.yaml",
        "source": "chen",
        "where": "Section III-B, Fig. 2(b) and the paragraph before Definition (heterogeneous "
        "persistent)",
        "stated": "Heterogeneous constraint NON-consistent: A3 keeps three distances (to A1, A2, A4) "
        "while A4 only keeps its distance to A2 and can orbit around it, so A3 cannot "
        "fulfil all three: rigid but not persistent.",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "constraint_consistent": False,
            "persistent": False,
        },
        "reason": "the figure is not in the LaTeX source; the graph follows the caption (A3 -> A1, "
        "A2, A4; A4 -> A2) on the core A1 <-> A2, as tests/catalogue.fig2b",
    },
    {
        "file": "chen-fig2a-consistent.yaml",
        "source": "chen",
        "where": "Section III-B, Fig. 2(a)",
        "stated": "Heterogeneous constraint consistent counterpart of Fig. 2(b): no agent keeps more "
        "than two constraints, so the rigid formation is persistent.",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "constraint_consistent": True,
            "persistent": True,
            "structure": "two-coleaders",
            "dof": {"A1": 1, "A2": 1, "A3": 0, "A4": 0},
        },
        "reason": "figure not in the source; encoded as Fig. 2(b) with the A3-A4 edge reversed (A4 -> "
        "A3), which removes the caption's conflict",
    },
    {
        "file": "chen-fig3-merge-two-coleaders.yaml",
        "source": "chen",
        "where": "Section IV-B, Fig. 3, eq. (Rn+1_distance_two_leaders) and Proposition 1",
        "stated": "A distance agent R(n+1) merging by R1 -> R(n+1) and R(n+1) -> R2 into a formation "
        "whose co-leaders R1, R2 are linked gives an (n+1)-agent minimally heterogeneous "
        "persistent formation (interconnection merging via a co-leader).",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "two-coleaders",
            "dof": {"R1": 0, "R2": 1, "R3": 0, "R4": 1},
            "merge_cases": {"R4": "interconnection-coleader"},
        },
        "reason": "n = 3 instance of the figure's graph (R3 -> R1, R3 -> R2 complete the original "
        "formation); the text says the link is R2 -> R1 but the equation has R1 -> R2, "
        "which is used",
    },
    {
        "file": "chen-fig4-merge-one-leader.yaml",
        "source": "chen",
        "where": "Section IV-C, Fig. 4, eq. (n+1_one_leader_distance_based) and Proposition 2",
        "stated": "R(n+1) merging by the leader's edge R1 -> R(n+1) and R(n+1) -> R2 into a "
        "one-leader minimally heterogeneous persistent formation (R1, R2 distance agents, "
        "R2 -> R1) gives a minimally heterogeneous persistent formation (interconnection "
        "via the leader).",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "two-coleaders",
            "dof": {"R1": 1, "R2": 0, "R3": 0, "R4": 1},
            "merge_cases": {"R4": "interconnection-leader"},
        },
        "reason": "n = 3 instance: R2 -> R1, R2 -> R3 (distance), R3 -> R1, R3 -> R2 (bearing) is "
        "one-leader [R1]; R4 joins as in the figure",
    },
    {
        "file": "chen-fig4-original-one-leader.yaml",
        "source": "chen",
        "where": "Section III-B (one-leader definition) and Section IV-C (original formation of Fig. "
        "4)",
        "stated": "The original formation of the one-leader merge: the leader R1 has two DOF and "
        "every other agent zero (one-leader minimally heterogeneous persistent).",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "one-leader",
            "dof": {"R1": 2, "R2": 0, "R3": 0},
        },
        "reason": "n = 3 original formation of the Fig. 4 instance",
    },
    {
        "file": "chen-fig5-unilateral.yaml",
        "source": "chen",
        "where": "Section IV-D, Fig. 5, eq. (n+1_unilateral_distance) and Proposition 3",
        "stated": "A distance agent R(n+1) establishing two links unilaterally to non-collinear R1, "
        "R2 keeps the formation minimally heterogeneous persistent; the DOF of the old "
        "agents are unchanged (C1 unilateral merging).",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "one-leader",
            "dof": {"R1": 2, "R2": 0, "R3": 0, "R4": 0},
            "merge_cases": {"R4": "unilateral"},
        },
        "reason": "Fig. 4's original one-leader formation plus R4 -> R1, R4 -> R2",
    },
    {
        "file": "chen-fig5-unilateral-collinear.yaml",
        "source": "tay",
        "where": "Tay & Whiteley 1985 (vertex addition needs non-collinear neighbours); the seed "
        "paper's Proposition 3 excludes it ('R1 and R2, which are not collinear')",
        "stated": "With R(n+1) exactly collinear with R1 and R2 its two distance constraints are "
        "parallel (the two circles are tangent at R(n+1)): generically rigid graph, but NOT "
        "infinitesimally rigid at this position.",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
        },
        "reason": "special (collinear/tangency) position of chen-fig5-unilateral with exactly "
        "representable coordinates",
    },
    {
        "file": "sw-triangle-three-lengths-one-direction.yaml",
        "source": "sw",
        "where": "Theorem (direction-length count): 2|V|-2 edges, each subgraph <= 2|V'|-2, "
        "pure-length / pure-direction subgraphs <= 2|V'|-3",
        "stated": "A triangle with its three lengths and one direction: 4 = 2n-2 edges, the "
        "pure-length part is a Laman triangle (3 = 2*3-3): generically (minimally) "
        "direction-length rigid; the direction removes the rotation.",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "lengths A->B, A->C, B->C from distance agents, the direction C->A from bearing "
        "agent C",
    },
    {
        "file": "sw-rectangle-adjacent-lengths.yaml",
        "source": "sw",
        "where": "Theorem (direction-length count); CAD rectangle: four side directions plus two side "
        "lengths",
        "stated": "A quadrilateral with the directions of its four sides and the lengths of two "
        "adjacent sides (6 = 2n-2, count satisfied): generically rigid, and infinitesimally "
        "rigid at the rectangle.",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "sides P1P2 and P2P3 carry a length and a direction (distance agent <-> bearing "
        "agent), P3P4 and P4P1 a direction from bearing agent P4",
    },
    {
        "file": "sw-rectangle-opposite-lengths.yaml",
        "source": "sw",
        "where": "Theorem (direction-length count) for the graph; first-order theory of "
        "direction-length designs (Whiteley, companion paper 'geometry of directions and "
        "lengths') for the special position",
        "stated": "Directions of the four sides plus the lengths of two OPPOSITE sides: the count "
        "holds (generically rigid), but at a rectangle the two direction-only sides are "
        "parallel, so the height can change to first order: NOT infinitesimally rigid (one "
        "non-trivial motion); in fact every rectangle of the same width satisfies all six "
        "constraints, so the realizations form a continuum.",
        "properties": {
            "class": "heterogeneous",
            "realization_continuum": True,
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
            "nontrivial_motions": 1,
        },
        "reason": "special position: sides P2P3 and P4P1 (direction-only) are parallel",
    },
    {
        "file": "sw-quadrilateral-opposite-lengths-generic.yaml",
        "source": "sw",
        "where": "Theorem (direction-length count)",
        "stated": "The same direction-length graph as sw-rectangle-opposite-lengths at a generic "
        "quadrilateral (no two sides parallel): rigid and infinitesimally rigid.",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "generic counterpart of the rectangle special position",
    },
    {
        "file": "sw-overbraced-mixed-subgraph.yaml",
        "source": "sw",
        "where": "Theorem (direction-length count): every subgraph must satisfy |E'| <= 2|V'|-2",
        "stated": "Six = 2n-2 constraints on four points, but the three points A, B, C carry five (> "
        "2*3-2 = 4): the count fails, so the framework is generically flexible (D hangs by "
        "one edge) although the total count is right.",
        "properties": {
            "class": "heterogeneous",
            "generically_rigid": False,
            "minimal": False,
            "infinitesimally_rigid": False,
        },
        "reason": "A <-> B length + direction, C -> A, C -> B, A -> C lengths (dependent), D -> A one "
        "length",
    },
    {
        "file": "sw-overbraced-direction-pair.yaml",
        "source": "sw",
        "where": "Theorem (direction-length count): a pure-direction subgraph must satisfy |E'| <= "
        "2|V'|-3",
        "stated": "Two direction constraints on the same pair (B1 -> B2 and B2 -> B1 fix one line "
        "twice) plus two lengths from D: 4 = 2n-2 edges but the pure-direction pair has 2 > "
        "2*2-3 = 1: generically flexible (the B1-B2 distance is free).",
        "properties": {
            "class": "heterogeneous",
            "realization_continuum": True,
            "generically_rigid": False,
            "minimal": False,
            "infinitesimally_rigid": False,
        },
        "reason": "reciprocal bearing edges in a non-rigid formation",
    },
    {
        "file": "hendrickx-minimally-rigid-outdeg2.yaml",
        "source": "hendrickx",
        "where": "Theorem 3 (a minimally rigid graph is persistent iff no vertex has out-degree > 2) "
        "and the DOF count of minimally persistent graphs (Sec. 5)",
        "stated": "K4 minus an edge oriented with out-degrees 0, 1, 2, 2: minimally rigid and "
        "persistent; the DOF {2, 1, 0, 0} sum to 3 (the leader A and first follower B, "
        "which measures A).",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "constraint_consistent": True,
            "persistent": True,
            "structure": "leader-first-follower",
            "dof": {"A": 2, "B": 1, "C": 0, "D": 0},
        },
        "reason": "acyclic orientation B -> A, C -> A, C -> B, D -> B, D -> C",
    },
    {
        "file": "hendrickx-minimally-rigid-outdeg3.yaml",
        "source": "hendrickx",
        "where": "Theorem 3 (minimally rigid: persistent iff out-degrees <= 2)",
        "stated": "The same undirected graph oriented so that D keeps three distances (D -> A, B, C): "
        "rigid but NOT persistent (not constraint consistent).",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "constraint_consistent": False,
            "persistent": False,
        },
        "reason": "D has out-degree 3 in a minimally rigid graph",
    },
    {
        "file": "hendrickx-k4-redundant-persistent.yaml",
        "source": "hendrickx",
        "where": "Persistence criterion for graphs with redundant edges (Theorem: persistent iff "
        "every subgraph obtained by removing out-edges of vertices with out-degree > 2 down "
        "to 2 is rigid)",
        "stated": "K4 with D -> A, B, C and the cycle A -> B -> C -> A: rigid with one redundant "
        "edge; every choice of two of D's three edges leaves a rigid graph, so it is "
        "persistent although D has out-degree 3.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": False,
            "infinitesimally_rigid": True,
            "constraint_consistent": True,
            "persistent": True,
        },
        "reason": "as tests/catalogue.k4_distance_redundant, other positions",
    },
    {
        "file": "hendrickx-redundant-not-persistent.yaml",
        "source": "hendrickx",
        "where": "Persistence criterion for graphs with redundant edges",
        "stated": "K4 on A, B, C, D plus E attached by A -> E and D -> E is rigid (one redundant "
        "edge), but D (out-degree 4) keeping only D -> A and D -> B leaves E held by one "
        "edge: a non-rigid subgraph, so NOT persistent.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": False,
            "constraint_consistent": False,
            "persistent": False,
        },
        "reason": "rigid graph with redundancy whose out-degree reduction can drop a needed edge",
    },
    {
        "file": "hendrickx-fig1a-star.yaml",
        "source": "hendrickx",
        "where": "Fig. 1(a) caption ('agents 2, 3 and 4 try to maintain their respective distances "
        "toward agent 1 ... only (b) is persistent')",
        "stated": "Agents 2, 3, 4 each keep their distance to agent 1 only: 3 < 2n-3 = 5 constraints, "
        "not rigid, hence NOT persistent.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": False,
            "infinitesimally_rigid": False,
            "persistent": False,
        },
        "reason": "the caption's constraints only (the figure itself is not available)",
    },
    {
        "file": "hendrickx-triangle-cyclic.yaml",
        "source": "hendrickx",
        "where": "Theorem 3 and the DOF count (sum 3 over a minimally persistent graph); cyclic "
        "triangle = three co-leaders (Yu et al. 2009)",
        "stated": "The cyclically oriented triangle A -> B -> C -> A is minimally persistent with DOF "
        "{1, 1, 1} (three co-leaders).",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "three-coleaders",
            "dof": {"A": 1, "B": 1, "C": 1},
        },
        "reason": "smallest co-leader formation",
    },
    {
        "file": "hendrickx-triangle-acyclic.yaml",
        "source": "hendrickx",
        "where": "Sec. 6 (acyclic / cycle-free persistent graphs: leader, first follower, then "
        "vertices with out-degree 2)",
        "stated": "The acyclic triangle B -> A, C -> A, C -> B is minimally persistent: leader A (2 "
        "DOF), first follower B (1 DOF).",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "leader-first-follower",
            "dof": {"A": 2, "B": 1, "C": 0},
        },
        "reason": "smallest leader-follower formation",
    },
    {
        "file": "yu-leader-follower-five.yaml",
        "source": "yu",
        "where": "Yu et al. 2009, Sec. 2 (Theorem 2.3 DOF allocation; leader-follower structure)",
        "stated": "Minimally persistent five-agent formation with DOF {2, 1, 0, 0, 0} whose 1-DOF "
        "agent F measures the leader L: leader-follower.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "leader-first-follower",
            "dof": {"L": 2, "F": 1, "X": 0, "Q": 0, "Z": 0},
        },
        "reason": "acyclic Henneberg (vertex-addition) construction from the leader-follower seed",
    },
    {
        "file": "summers-leader-remote-follower.yaml",
        "source": "yu",
        "where": "Summers et al. 2011, Sec. II (leader-remote-follower: DOF {2, 1, 0, ...}, the 1-DOF "
        "agent not a neighbour of the leader)",
        "stated": "Minimally persistent with DOF {2, 1, 0, 0} where the 1-DOF agent F is not adjacent "
        "to the leader L (F -> A, A -> B, B -> F is a cycle): leader-remote-follower.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "leader-remote-follower",
            "dof": {"L": 2, "A": 0, "B": 0, "F": 1},
        },
        "reason": "two triangles L-A-B and A-B-F sharing A-B; L and F not adjacent",
    },
    {
        "file": "summers-coleader.yaml",
        "source": "yu",
        "where": "Summers et al. 2011, Sec. II (coleader: DOF {1, 1, 1, 0, ...})",
        "stated": "Three co-leaders A, B, C in a cycle (one constraint each) and a follower D with "
        "two: minimally persistent, coleader structure.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "three-coleaders",
            "dof": {"A": 1, "B": 1, "C": 1, "D": 0},
        },
        "reason": "cyclic triangle plus a vertex addition",
    },
    {
        "file": "zhao-triangle.yaml",
        "source": "zhao",
        "where": "Sec. III (infinitesimal bearing rigidity, rank(R_B) = dn - d - 1) ; Theorem 8 (in "
        "R^2 infinitesimal bearing rigidity <=> infinitesimal distance rigidity)",
        "stated": "A non-degenerate triangle with bearing constraints on its three edges is "
        "infinitesimally bearing rigid (rank 3 = 2n-3).",
        "properties": {
            "class": "bearing-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "generic triangle",
    },
    {
        "file": "zhao-collinear-triangle.yaml",
        "source": "zhao",
        "where": "Sec. III (bearing rigidity <=> infinitesimal bearing rigidity; collinear "
        "frameworks)",
        "stated": "Three collinear points with all three bearings along the line: the bearings cannot "
        "fix where the middle point sits on the line, so the framework is NOT "
        "(infinitesimally) bearing rigid, although the graph is generically bearing rigid "
        "(the sliding is a finite motion: a continuum of realizations).",
        "properties": {
            "class": "bearing-only",
            "realization_continuum": True,
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
            "nontrivial_motions": 1,
        },
        "reason": "special collinear position with exactly representable coordinates (C = 3 B); the "
        "bearing rays overlap",
    },
    {
        "file": "zhao-square-bearing.yaml",
        "source": "zhao",
        "where": "Sec. III examples (a quadrilateral without a diagonal is not bearing rigid) ; "
        "Theorem 8",
        "stated": "Bearing-only 4-cycle on a square: every rectangle has the same bearings, so NOT "
        "bearing rigid (4 < 2n-3 = 5 constraints).",
        "properties": {
            "class": "bearing-only",
            "generically_rigid": False,
            "infinitesimally_rigid": False,
        },
        "reason": "bearing counterpart of PyRigi's Square",
    },
    {
        "file": "zhao-diamond-bearing.yaml",
        "source": "zhao",
        "where": "Theorem 8 (R^2: infinitesimally bearing rigid iff infinitesimally distance rigid) "
        "applied to PyRigi's Diamond",
        "stated": "Square with one diagonal (K4 minus an edge), bearing-only: infinitesimally bearing "
        "rigid.",
        "properties": {
            "class": "bearing-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "bearing counterpart of PyRigi's Diamond",
    },
    {
        "file": "zhao-k33-ellipse-bearing.yaml",
        "source": "zhao",
        "where": "Theorem 8 (R^2 equivalence of infinitesimal bearing and distance rigidity) with "
        "Bolker & Roth 1980 (K3,3 on a conic)",
        "stated": "K3,3 with its six points on an ellipse, bearing-only: generically bearing rigid "
        "graph, but NOT infinitesimally bearing rigid at this position; since infinitesimal "
        "bearing rigidity is equivalent to bearing rigidity (bearing equations are linear "
        "in the positions), other shapes with the same bearings exist arbitrarily close: a "
        "continuum of realizations.",
        "properties": {
            "class": "bearing-only",
            "realization_continuum": True,
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
            "nontrivial_motions": 1,
        },
        "reason": "special position: x = 0.4 + 2.3 cos t, y = -0.3 + 1.1 sin t",
    },
    {
        "file": "zhao-k33-offconic-bearing.yaml",
        "source": "zhao",
        "where": "Theorem 8 with Bolker & Roth 1980",
        "stated": "The same bearing-only K3,3 with one point moved off the ellipse (radially by 15%): "
        "infinitesimally bearing rigid.",
        "properties": {
            "class": "bearing-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "generic counterpart of zhao-k33-ellipse-bearing",
    },
    {
        "file": "eren-bearing-laman.yaml",
        "source": "eren",
        "where": "Sec. 3 (bearing / parallel rigidity in the plane: generically rigid iff the graph "
        "contains a Laman spanning subgraph, 2n-3 edges)",
        "stated": "A bearing-only formation on a Laman graph (7 = 2n-3 edges, built by vertex "
        "additions) is bearing rigid at generic positions.",
        "properties": {
            "class": "bearing-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "Henneberg type-I construction, bearing-only",
    },
    {
        "file": "eren-bearing-overbraced.yaml",
        "source": "eren",
        "where": "Sec. 3 (Laman condition on every subgraph for bearing rigidity)",
        "stated": "Seven = 2n-3 bearing constraints on five agents, but six of them on the four "
        "agents A-D (K4, > 2*4-3 = 5) and E attached by one: NOT bearing rigid.",
        "properties": {
            "class": "bearing-only",
            "generically_rigid": False,
            "minimal": False,
            "infinitesimally_rigid": False,
        },
        "reason": "right total count, over-braced subgraph",
    },
    {
        "file": "trinh-bearing-lff.yaml",
        "source": "lff",
        "where": "Sec. II (leader-first-follower graphs: leader without out-edges, first follower "
        "measuring only the leader, every other agent two earlier agents)",
        "stated": "Bearing-only leader-first-follower formation on four agents: infinitesimally "
        "bearing rigid, DOF {2, 1, 0, 0} with the first follower measuring the leader.",
        "properties": {
            "class": "bearing-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
            "persistent": True,
            "structure": "leader-first-follower",
            "dof": {"L": 2, "F": 1, "X": 0, "Q": 0},
        },
        "reason": "LFF graph",
    },
    {
        "file": "pyrigi-square.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.Square; test_inf_flexes: "
        "len(Square().inf_flexes(include_trivial=False)) == 1",
        "stated": "The 4-cycle on the unit square has exactly one non-trivial infinitesimal flex (not "
        "rigid).",
        "properties": {
            "class": "distance-only",
            "realization_continuum": True,
            "generically_rigid": False,
            "infinitesimally_rigid": False,
            "nontrivial_motions": 1,
        },
        "reason": "flexible 4-bar linkage",
    },
    {
        "file": "pyrigi-diamond.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.Diamond; test_is_inf_rigid, test_is_min_inf_rigid",
        "stated": "K4 minus an edge on the unit square (diagonal 0-2) is minimally infinitesimally "
        "rigid.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "Laman graph, generic enough",
    },
    {
        "file": "pyrigi-k4-circular.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.Complete(4, dim=2) (vertices of a regular polygon); test_is_inf_rigid, "
        "test_is_not_min_inf_rigid",
        "stated": "K4 on the four vertices of a square inscribed in the unit circle is "
        "infinitesimally rigid but not minimally (one redundant edge).",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": False,
            "infinitesimally_rigid": True,
        },
        "reason": "redundant rigid",
    },
    {
        "file": "pyrigi-collinear-triangle.yaml",
        "source": "pyrigi",
        "where": "Framework.Collinear(graphs.Complete(3), dim=2); test_is_inf_flexible",
        "stated": "A triangle with its three vertices on a line is infinitesimally flexible "
        "(generically rigid graph at a special position).",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
            "nontrivial_motions": 1,
        },
        "reason": "collinear special position",
    },
    {
        "file": "pyrigi-k23.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.CompleteBipartite(2, 3); test_is_inf_flexible",
        "stated": "K2,3 (6 < 2n-3 = 7 edges) is infinitesimally flexible.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": False,
            "infinitesimally_rigid": False,
        },
        "reason": "too few edges",
    },
    {
        "file": "pyrigi-k33-generic.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.CompleteBipartite(3, 3) (default realization on two circles); "
        "test_is_inf_rigid, test_is_min_inf_rigid",
        "stated": "K3,3 at PyRigi's general realization is minimally infinitesimally rigid.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "six points not on a conic",
    },
    {
        "file": "pyrigi-k33-dixon1.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.CompleteBipartite(3, 3, 'dixonI'); test_is_inf_flexible; continuous "
        "flexibility: Dixon 1899",
        "stated": "K3,3 with one part on the y axis and the other on the x axis (Dixon I, a "
        "degenerate conic) is infinitesimally flexible; this is Dixon's first mechanism, "
        "continuously deformable (Dixon 1899), so its constraints have a continuum of "
        "realizations.",
        "properties": {
            "class": "distance-only",
            "realization_continuum": True,
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
        },
        "reason": "special position: the two axes form a conic",
    },
    {
        "file": "pyrigi-k33-plus-edge.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.K33plusEdge (parts on the lines x = 0 and x = 1, extra edge 0-1); "
        "test_is_inf_rigid, test_is_not_min_inf_rigid",
        "stated": "K3,3 plus the edge 0-1, parts on two parallel lines, is infinitesimally rigid (not "
        "minimally: one redundant edge).",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": False,
            "infinitesimally_rigid": True,
        },
        "reason": "K3,3 alone is flexible here (two lines = a conic); the extra edge removes the flex",
    },
    {
        "file": "pyrigi-prism-generic.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.ThreePrism() (general realization); test_is_inf_rigid, "
        "test_is_min_inf_rigid",
        "stated": "The triangular prism at PyRigi's general realization is minimally infinitesimally "
        "rigid.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "lines 0-3, 1-4, 2-5 not concurrent",
    },
    {
        "file": "pyrigi-prism-parallel.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.ThreePrism('parallel'); test_is_inf_flexible",
        "stated": "The triangular prism whose three connecting bars are parallel is infinitesimally "
        "flexible.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
            "nontrivial_motions": 1,
        },
        "reason": "special position (bars meet at infinity)",
    },
    {
        "file": "pyrigi-prism-flexible.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.ThreePrism('flexible'); test_is_inf_flexible, test_inf_flexes (one "
        "non-trivial flex)",
        "stated": "The prism made of two congruent translated triangles joined by parallel equal bars "
        "is continuously flexible ('a continuously flexible realization'): one non-trivial "
        "infinitesimal flex and a continuum of realizations.",
        "properties": {
            "class": "distance-only",
            "realization_continuum": True,
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
            "nontrivial_motions": 1,
        },
        "reason": "parallelogram mechanism",
    },
    {
        "file": "pyrigi-wheel4.yaml",
        "source": "pyrigi",
        "where": "frameworkDB.Wheel(4); test_is_inf_rigid",
        "stated": "The wheel on a 4-cycle (rim on the unit circle, hub at the centre) is "
        "infinitesimally rigid (8 edges, one redundant).",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": False,
            "infinitesimally_rigid": True,
        },
        "reason": "redundantly braced",
    },
    {
        "file": "whiteley-prism-concurrent.yaml",
        "source": "whiteley",
        "where": "Prism: infinitesimally flexible iff the lines a_i b_i are concurrent (projective "
        "condition)",
        "stated": "Triangular prism whose three connecting bars lie on lines through one point O = "
        "(0.37, -0.58): NOT infinitesimally rigid.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
            "nontrivial_motions": 1,
        },
        "reason": "inner triangle b_i = O + t_i (a_i - O), t = (0.45, 0.6, 0.38)",
    },
    {
        "file": "whiteley-prism-nonconcurrent.yaml",
        "source": "whiteley",
        "where": "Prism: infinitesimally rigid when the three lines are not concurrent",
        "stated": "The same prism with b_2 moved off the line through O: infinitesimally rigid.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "generic counterpart of whiteley-prism-concurrent",
    },
    {
        "file": "bolker-k33-ellipse.yaml",
        "source": "bolker",
        "where": "Bolker & Roth 1980: K3,3 in the plane is infinitesimally flexible iff its six "
        "points lie on a conic",
        "stated": "K3,3 (distance) with its six points on an ellipse: NOT infinitesimally rigid.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": False,
            "nontrivial_motions": 1,
        },
        "reason": "x = 0.4 + 2.3 cos t, y = -0.3 + 1.1 sin t",
    },
    {
        "file": "bolker-k33-offconic.yaml",
        "source": "bolker",
        "where": "Bolker & Roth 1980: K3,3 in the plane is infinitesimally flexible iff its six "
        "points lie on a conic",
        "stated": "K3,3 (distance) with one point moved off the ellipse: infinitesimally rigid.",
        "properties": {
            "class": "distance-only",
            "generically_rigid": True,
            "minimal": True,
            "infinitesimally_rigid": True,
        },
        "reason": "x = 0.4 + 2.3 cos t, y = -0.3 + 1.1 sin t with W2 moved radially by 15%",
    },
]
