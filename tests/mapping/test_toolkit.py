"""archcad.mapping re-exports every module's public names and loads scipy.sparse only when needed."""

import importlib
import subprocess
import sys

import archcad.mapping

MODULES = ("alignment", "boundary", "cache", "foldover", "laplace", "placement", "star", "topology")


def test_the_package_exports_exactly_the_modules_public_names():
    names = set()
    for module in MODULES:
        public = importlib.import_module(f"archcad.mapping.{module}").__all__
        assert not [name for name in public if name.startswith("_")]
        names.update(public)
    assert set(archcad.mapping.__all__) == names
    for name in names:
        assert getattr(archcad.mapping, name) is not None


def test_importing_the_toolkit_does_not_load_scipy_sparse_solving_does():
    code = (
        "import sys\nimport numpy as np\nfrom archcad.structure import Template\n"
        "from archcad.mapping import boundary_vertices, harmonic_interior, untangle\n"
        "print('scipy.sparse' in sys.modules)\n"
        "v = np.array([[i, j, k] for i in (0, 1) for j in (0, 1) for k in (0, 1)], dtype=float)\n"
        "faces = [[0, 2, 6, 4], [1, 5, 7, 3], [0, 4, 5, 1], [2, 3, 7, 6], [0, 1, 3, 2], [4, 6, 7, 5]]\n"
        "cube = Template.from_cells(v, [faces], ['cube'], np.eye(3))\n"
        "b = boundary_vertices(cube)\nharmonic_interior(cube, b, cube.vertices[b])\n"
        "print('scipy.sparse' in sys.modules)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "True"]
