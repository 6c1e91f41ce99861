"""GUI side of the document objects: their icons in the tree."""
from . import icon


class SceneViewProvider:
    def __init__(self, vobj):
        vobj.Proxy = self
        vobj.Transparency = 70
        vobj.ShapeColor = (0.55, 0.75, 1.0)

    def attach(self, vobj):
        self.Object = vobj.Object

    def getIcon(self):
        return icon("scene.svg")

    def __getstate__(self):
        return None

    def __setstate__(self, state):
        return None

    dumps, loads = __getstate__, __setstate__
