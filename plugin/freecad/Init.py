# Caustic Design: run by FreeCAD at start-up, in the console (freecadcmd) and the GUI.
# Registers the importer of caustic surface files and design scenes (File > Open, Import).
import FreeCAD

FreeCAD.addImportType("Caustic surface or design scene (*.json)", "caustic_freecad.importer")
