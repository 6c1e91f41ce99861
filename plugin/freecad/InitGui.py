# Caustic Design: run by FreeCAD's GUI at start-up (not by freecadcmd). Adds the workbench;
# its commands are loaded when it is first activated.
import FreeCADGui


class CausticDesignWorkbench(FreeCADGui.Workbench):
    MenuText = "Caustic Design"
    ToolTip = "Design freeform reflectors and refractors that cast a chosen light pattern"

    def __init__(self):
        import caustic_freecad

        self.__class__.Icon = caustic_freecad.icon("workbench.svg")

    def Initialize(self):
        from caustic_freecad import commands

        self.appendToolbar("Caustic Design", commands.NAMES)
        self.appendMenu("Caustic Design", commands.NAMES)

    def Activated(self):
        pass

    def Deactivated(self):
        pass

    def GetClassName(self):
        return "Gui::PythonWorkbench"


FreeCADGui.addWorkbench(CausticDesignWorkbench())
