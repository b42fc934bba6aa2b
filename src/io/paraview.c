/* open_in_paraview.py, written into a run's output folder: a ParaView Python script that
 * opens the run as a person would want to see it first (spheres of the particles' radii
 * coloured by layer, the walls, the contact network ready to switch on), so nobody has to
 * find Glyph and its scale array by hand. It only uses paraview.simple. */
#include "io/io.h"

#include <errno.h>
#include <string.h>

static const char script_head[] =
    "# Opens this granite run in ParaView: the particles as spheres of their radii coloured\n"
    "# by layer, the walls, and the contact network (hidden; tick 'contacts' in the\n"
    "# Pipeline Browser to see the force chains, coloured by the normal force fn).\n"
    "#   paraview --script=open_in_paraview.py\n"
    "#   or in ParaView: View > Python Shell > Run Script\n"
    "#   pvbatch open_in_paraview.py [out.png]   renders the last frame to a picture (on a\n"
    "#   machine without a display: xvfb-run -a -s '-screen 0 1600x1200x24' pvbatch ...)\n"
    "import os\n"
    "import sys\n"
    "from paraview.simple import *\n"
    "\n"
    "here = os.path.dirname(os.path.abspath(__file__))\n";

static const char script_body[] =
    "view = GetActiveViewOrCreate('RenderView')\n"
    "particles = PVDReader(registrationName='particles',\n"
    "                      FileName=os.path.join(here, 'particles.pvd'))\n"
    "spheres = Glyph(registrationName='spheres', Input=particles, GlyphType='Sphere')\n"
    "spheres.ScaleArray = ['POINTS', 'radius']\n"
    "spheres.ScaleFactor = 2.0          # the glyph sphere's radius is 0.5: 2 r across\n"
    "spheres.GlyphMode = 'All Points'\n"
    "spheres.OrientationArray = ['POINTS', 'No orientation array']\n"
    "spheres.GlyphType.ThetaResolution = 16\n"
    "spheres.GlyphType.PhiResolution = 12\n"
    "shown = Show(spheres, view)\n"
    "ColorBy(shown, ('POINTS', 'layer'))\n"
    "layers = GetColorTransferFunction('layer')\n"
    "layers.ApplyPreset('Rainbow Uniform', True)\n"
    "shown.SetScalarBarVisibility(view, True)\n"
    "if os.path.exists(os.path.join(here, 'walls.vtp')):\n"
    "    walls = XMLPolyDataReader(registrationName='walls',\n"
    "                              FileName=[os.path.join(here, 'walls.vtp')])\n"
    "    w = Show(walls, view)\n"
    "    w.ColorArrayName = ['POINTS', '']   # one colour: ColorBy(w, None) fails in 5.11\n"
    "    w.DiffuseColor = [0.2, 0.2, 0.2]\n"
    "    w.AmbientColor = [0.2, 0.2, 0.2]\n"
    "    w.LineWidth = 3.0\n"
    "    w.Opacity = 0.4 if dim == 3 else 1.0\n"
    "if has_contacts and os.path.exists(os.path.join(here, 'contacts.pvd')):\n"
    "    contacts = PVDReader(registrationName='contacts',\n"
    "                         FileName=os.path.join(here, 'contacts.pvd'))\n"
    "    c = Show(contacts, view)\n"
    "    ColorBy(c, ('CELLS', 'fn'))\n"
    "    c.LineWidth = 2.0\n"
    "    Hide(contacts, view)\n"
    "scene = GetAnimationScene()\n"
    "scene.UpdateAnimationUsingDataTimeSteps()\n"
    "scene.AnimationTime = particles.TimestepValues[-1] if particles.TimestepValues else 0.0\n"
    "view.ViewTime = scene.AnimationTime\n"
    "if dim == 2:\n"
    "    view.InteractionMode = '2D'\n"
    "view.ResetCamera()\n"
    "Render()\n"
    "if len(sys.argv) > 1 and sys.argv[1].endswith('.png'):\n"
    "    SaveScreenshot(sys.argv[1], view, ImageResolution=[1200, 800])\n";

int gr_paraview_script_write(const char *dir, int dim, bool contacts, gr_diag *d)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/open_in_paraview.py", dir);
    FILE *f = fopen(path, "w");
    if (!f)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    fputs(script_head, f);
    fprintf(f, "dim = %d\nhas_contacts = %s\n", dim, contacts ? "True" : "False");
    fputs(script_body, f);
    int bad = ferror(f);
    if (fclose(f) || bad)
        return gr_diag_set(d, GR_ERR_IO, "cannot write %s: %s", path, strerror(errno));
    return GR_OK;
}
