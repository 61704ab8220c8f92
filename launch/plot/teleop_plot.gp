# teleop_plot.gp: the figure of a teleoperation run — stacked panels sharing
# the time axis (positions, forces, function errors), in the style of the
# thesis's bilateral figures 4-14 … 4-18, and for planar mechanisms an x–y
# panel of their tip paths in a column on the right. The figure's contract
# is in launch/include/teleop/launch/plot.hpp.
#
# launch/src/plot.cpp reads the run's trace, decides which panels and series
# this run has, writes their samples to a data file and runs
#     gnuplot -e "name=value" … teleop_plot.gp
# with the variables below. How the figure looks is decided here.
#
#   datafile       whitespace-separated columns: 1 = t [s], then series k in
#                  column k+1, already in its panel's unit (mm, N), then the
#                  x–y path k's x and y [mm] in columns nseries+2k and
#                  nseries+2k+1 (nseries: the number of series); NaN = gap
#   outfile        the PNG to write
#   figure_title   the title line (plain text)
#   figure_note    small print in the bottom-right corner (plain text)
#   tmin, tmax     the time axis [s]
#   Arrays, one element per panel p (top to bottom; absent when the trace has
#   nothing over time to plot, only an x–y panel):
#   panel_ylabel[p], panel_y2label[p]   axis labels (enhanced text; the right
#                  axis is shown only when a line of the panel is on it)
#   Arrays, one element per series k:
#   series_panel[k]   the panel it is drawn in
#   series_kind[k]    what it is: a kind of the style table below
#   series_colour[k]  palette colour (1, 2, …) of the palette kinds
#   series_axis[k]    1 left axis, 2 right axis
#   series_key[k]     its key entry (enhanced text)
#   Optional, one element per phase i (a run with phases), by start time:
#   nphases, phase_start[i], phase_end[i] [s], phase_name[i] (plain text):
#   shaded in turn behind every panel, named at the top of the first.
#   Optional, the x–y panel (a trace with a mechanism's tip_x_M, tip_y_M),
#   everything in mm in the plane's world frame, drawn at equal scale:
#   xy_range[4]       xmin, xmax, ymin, ymax: the plotted range
#   path_kind[k]      'tip' (the tip's path), 'reference' (dashed) or 'hand'
#                     (the operator's hand target, thin grey)
#   path_colour[k]    palette colour of its mechanism (1, 2, …)
#   path_key[k]       its key entry (enhanced text)
#   workspace_rect[4i-3 … 4i]  workspace i's xmin, xmax, ymin, ymax (dotted)
#   workspace_key[i]  its key entry (enhanced text)
#   wall_face[4i-3 … 4i]  wall i's face x1, y1, x2, y2, already clipped to
#                     xy_range (a thick line)
#   wall_hatch[…]     x, y of the vertices of every wall's side (a strip
#                     behind the face, away from free space; clipped to
#                     xy_range), hatched; wall i's are vertices
#                     wall_hatch_end[i-1]+1 … wall_hatch_end[i] (fewer
#                     than 3: none; both absent when no wall has one)
#   wall_key[i]       its key entry (enhanced text)
#
# Curves are drawn in layers (0 shading, 1 references, estimates and noisy
# errors, 2 the measured trajectories, drawn last so they stay visible); the
# key lists the series of a panel in the order given. The x–y panel the
# same: references and hand targets first, the tips on top.

required = "datafile outfile figure_title figure_note tmin tmax"
# The time panels' arrays, unless an x–y panel comes alone.
if (!exists("path_kind") || exists("panel_ylabel")) {
  required = required . " panel_ylabel panel_y2label series_panel series_kind series_colour " \
    . "series_axis series_key"
}
do for [name in required] {
  if (!exists(name)) { exit error sprintf("teleop_plot.gp: %s is not set (see the script's header)", name) }
}

# ------------------------------------------------------------------ styles

# The kinds of one fixed style: line style i is the i-th kind.
fixed_kinds  = "master slave obstacle intent operator environment rfob_master rfob_slave eps_x eps_f"
fixed_layers = "2      2     1        1      2        2           1           1          2     1"
set style line 1  lc rgb '#1f77b4' lw 2.5          # x_m, master
set style line 2  lc rgb '#d62728' lw 1.5          # x_s, slave
set style line 3  lc rgb '#000000' lw 1.5 dt (9,5) # x_e, obstacle
set style line 4  lc rgb '#8c8c8c' lw 1            # x_h, operator intent
set style line 5  lc rgb '#1f77b4' lw 2.5          # f_op, operator (under −f_env when transparent)
set style line 6  lc rgb '#d62728' lw 1.5          # −f_env
set style line 7  lc rgb '#6baed6' lw 1 dt (5,3)   # f̂_m, master RFOB
set style line 8  lc rgb '#fb9a60' lw 1 dt (5,3)   # −f̂_s, slave RFOB
set style line 9  lc rgb '#6a3d9a' lw 1.5          # ε_x−
set style line 10 lc rgb '#33a02c' lw 1            # ε_F+

# The kinds drawn in palette colours (any number of manipulators and
# functions): line style 10·(j+1) + colour for the j-th kind.
palette_kinds  = "position rfob error_position error_force " \
               . "task_operator_x task_operator_y task_environment_x task_environment_y"
palette_layers = "2        1    2              1           1               1               2                  2"
palette = "#1f77b4 #d62728 #2ca02c #9467bd #ff7f0e #8c564b #e377c2 #17becf"
do for [c=1:words(palette)] {
  set style line 20+c lc rgb word(palette, c) lw 2           # x_<id>
  set style line 30+c lc rgb word(palette, c) lw 1 dt (5,3)  # f̂_<id>, RFOB
  set style line 40+c lc rgb word(palette, c) lw 1.5         # position-kind ε
  set style line 50+c lc rgb word(palette, c) lw 1           # force-kind ε
  # A tip's forces in its mechanism's colour: f_op broad, −f_env thin on
  # top (so they overlap under transparency); y dashed.
  set style line 60+c lc rgb word(palette, c) lw 2.5          # f_op,x
  set style line 70+c lc rgb word(palette, c) lw 2.5 dt (8,4) # f_op,y
  set style line 80+c lc rgb word(palette, c) lw 1.2          # −f_env,x
  set style line 90+c lc rgb word(palette, c) lw 1.2 dt (8,4) # −f_env,y
}

# The kind 'contact' is the shaded band of contact ticks (layer 0, on the
# right axis scaled to [0:1] when no line uses it).
contact_style = "fs transparent solid 0.14 noborder lc rgb '#f0a030'"

nseries = 0; npanels = 0
if (exists("series_kind")) { nseries = |series_kind|; npanels = |panel_ylabel| }
xy = exists("path_kind")
array series_style[nseries > 0 ? nseries : 1]
array series_layer[nseries > 0 ? nseries : 1]
do for [k=1:nseries] {
  series_style[k] = 0
  if (series_kind[k] eq 'contact') { series_style[k] = -1; series_layer[k] = 0 }
  do for [i=1:words(fixed_kinds)] {
    if (word(fixed_kinds, i) eq series_kind[k]) {
      series_style[k] = i
      series_layer[k] = word(fixed_layers, i) + 0
    }
  }
  do for [j=1:words(palette_kinds)] {
    if (word(palette_kinds, j) eq series_kind[k]) {
      series_style[k] = 10 * (j + 1) + (series_colour[k] - 1) % words(palette) + 1
      series_layer[k] = word(palette_layers, j) + 0
    }
  }
  if (series_style[k] == 0) {
    exit error sprintf("teleop_plot.gp: series %d has the unknown kind '%s'", k, series_kind[k])
  }
}

# ------------------------------------------------------------------ figure

set encoding utf8
# With an x–y panel the canvas is wider: the time panels keep their size and
# the x–y panel gets a column of its own on the right.
canvas_w = !xy ? 1400 : npanels > 0 ? 2100 : 1100
canvas_h = 1100
set terminal pngcairo enhanced size canvas_w,canvas_h font 'Sans,11' linewidth 1.0
set output outfile
set xrange [tmin:tmax]
set grid xtics ytics lc rgb '#d9d9d9' lw 1 dt 1
set border lw 1.2
set tics out nomirror
# Key in one row just above each panel's top-right corner, off the data.
set key at graph 1, graph 1.005 bottom right horizontal maxrows 1 nobox noopaque samplen 2.5 width 1.5 font ',10.5'
set multiplot title figure_title noenhanced font ',14'
# The time panels, stacked in [panel_left, panel_right] × [0.065, 0.935] of
# the screen with 0.045 between them (the same arithmetic as gnuplot's
# `layout npanels,1 margins …`, so a figure without x–y panel is as before).
panel_left = 115.0 / canvas_w  # room for ten-digit tick labels and the y label
panel_right = 1295.0 / canvas_w
panel_h = npanels > 0 ? (0.935 - 0.065 - (npanels - 1) * 0.045) / npanels : 0
panel_bottom(p) = 0.065 + (npanels - p) * (panel_h + 0.045)

# The plot clauses of series k: its curve (column k+1 of the data file) and
# its key entry.
look(k) = series_layer[k] == 0 ? "with fillsteps " . contact_style \
                               : sprintf("with lines ls %d", series_style[k])
curve_clause(k) = sprintf("datafile using 1:%d axes x1y%d %s notitle", k + 1, series_axis[k], look(k))
key_clause(k) = sprintf("keyentry %s title series_key[%d]", look(k), k)

# Phases: alternate shades behind the curves, a line where each begins.
if (exists("nphases")) {
  do for [i=1:nphases] {
    set object 100+i rect from first phase_start[i], graph 0 to first phase_end[i], graph 1 behind \
      fc rgb (i % 2 ? '#eef0fb' : '#f7f7f7') fs solid 1.0 noborder
    set arrow 100+i from first phase_start[i], graph 0 to first phase_start[i], graph 1 nohead \
      back lc rgb '#7777aa' lw 1 dt (4,4)
  }
}

do for [p=1:npanels] {
  if (exists("nphases")) {
    do for [i=1:nphases] {
      if (p == 1) {
        set label 100+i phase_name[i] at first phase_start[i], graph 0.97 offset 0.4,0 left \
          noenhanced front font ',9' tc rgb '#44448a'
      } else {
        unset label 100+i
      }
    }
  }
  # Curves in layer order without titles, then the key as keyentry items in
  # the given order (so the key reads f_op, −f_env, … whatever the drawing
  # order).
  clauses = ""; on_y2 = 0; band = 0
  do for [layer=0:2] {
    do for [k=1:nseries] {
      if (series_panel[k] == p && series_layer[k] == layer) { clauses = clauses . curve_clause(k) . ", " }
    }
  }
  do for [k=1:nseries] {
    if (series_panel[k] == p) {
      clauses = clauses . key_clause(k) . ", "
      if (series_layer[k] == 0) { band = 1 }
      if (series_layer[k] > 0 && series_axis[k] == 2) { on_y2 = 1 }
    }
  }
  set lmargin at screen panel_left
  set rmargin at screen panel_right
  set bmargin at screen panel_bottom(p)
  set tmargin at screen panel_bottom(p) + panel_h
  set ylabel panel_ylabel[p] offset 1,0
  set ytics nomirror
  # Ten significant digits: a narrow band around a large value (an RFOB
  # holding a weight, to µN) still gets distinct tick labels; %g drops the
  # trailing zeros of ordinary ticks.
  set format y '%.10g'
  set format y2 '%.10g'
  set autoscale y
  if (on_y2) {
    set y2label panel_y2label[p] offset -1,0
    set y2tics
    set autoscale y2
  } else {
    unset y2label
    unset y2tics
    if (band) { set y2range [0:1] }
  }
  if (p == npanels) {
    set format x '%g'
    set xlabel 'time t [s]'
    set label 99 figure_note at screen 0.995,0.008 right noenhanced font ',8' tc rgb '#888888'
  } else {
    set format x ''
    unset xlabel
  }
  set xzeroaxis lt 1 lc rgb '#999999' lw 1
  eval "plot " . clauses[1:strlen(clauses) - 2]
  if (p == npanels) { unset label 99 }
}

# ------------------------------------------------------------------ x–y panel

# Paths in layers: references and hand targets first, the tips on top.
path_layer(k) = path_kind[k] eq 'tip' ? 2 : 1
path_rgb(k) = word(palette, (path_colour[k] - 1) % words(palette) + 1)
path_look(k) = path_kind[k] eq 'tip' ? sprintf("lc rgb '%s' lw 2", path_rgb(k)) \
             : path_kind[k] eq 'reference' ? sprintf("lc rgb '%s' lw 1.3 dt (6,4)", path_rgb(k)) \
             : "lc rgb '#8c8c8c' lw 1"
path_clause(k) = sprintf("datafile using %d:%d with lines %s notitle", \
                         nseries + 2 * k, nseries + 2 * k + 1, path_look(k))
workspace_look = "lc rgb '#404040' lw 1.5 dt (3,3)"
wall_look = "lc rgb '#333333' lw 3.5"

if (xy) {
  # None of the time panels' decorations: phases, zero line, right axis.
  if (exists("nphases")) {
    do for [i=1:nphases] { unset object 100+i; unset arrow 100+i; unset label 100+i }
  }
  unset xzeroaxis
  unset y2label
  unset y2tics
  xmin = xy_range[1]; xmax = xy_range[2]; ymin = xy_range[3]; ymax = xy_range[4]
  # Equal scale (a circle is round): the largest area of the range's shape
  # in the column's box, at its top; the key goes below it.
  box_l = (npanels > 0 ? 1490.0 : 110.0) / canvas_w; box_r = (canvas_w - 30.0) / canvas_w
  box_b = 0.30; box_t = 0.935
  px_per_mm = (box_r - box_l) * canvas_w / (xmax - xmin)
  if ((box_t - box_b) * canvas_h / (ymax - ymin) < px_per_mm) {
    px_per_mm = (box_t - box_b) * canvas_h / (ymax - ymin)
  }
  xy_w = (xmax - xmin) * px_per_mm / canvas_w
  xy_h = (ymax - ymin) * px_per_mm / canvas_h
  xy_l = box_l + (box_r - box_l - xy_w) / 2
  set lmargin at screen xy_l
  set rmargin at screen xy_l + xy_w
  set tmargin at screen box_t
  set bmargin at screen box_t - xy_h
  set size ratio -1
  set xrange [xmin:xmax]
  set yrange [ymin:ymax]
  set format x '%g'
  set xlabel 'x [mm]'
  set ylabel 'y [mm]' offset 0,0
  set title 'tip paths (x–y)' font ',11'
  clauses = ""
  if (exists("workspace_rect")) {
    do for [i=1:|workspace_key|] {
      eval sprintf("set object %d rect from %.9g,%.9g to %.9g,%.9g back fs empty border %s", \
        200 + i, workspace_rect[4*i-3], workspace_rect[4*i-1], workspace_rect[4*i-2], \
        workspace_rect[4*i], workspace_look)
    }
  }
  # A wall: its face a thick line, the wall's side hatched behind it, so
  # the free side is the plain one.
  if (exists("wall_face")) {
    do for [i=1:|wall_key|] {
      eval sprintf("set arrow %d from %.9g,%.9g to %.9g,%.9g nohead front %s", 300 + i, \
        wall_face[4*i-3], wall_face[4*i-2], wall_face[4*i-1], wall_face[4*i], wall_look)
      first_vertex = i == 1 || !exists("wall_hatch") ? 1 : wall_hatch_end[i-1] + 1
      # Hatch lines across the face: pattern 4 draws '\', pattern 5 '/'.
      fx = wall_face[4*i-1] - wall_face[4*i-3]; fy = wall_face[4*i] - wall_face[4*i-2]
      pattern = abs(fx - fy) > abs(fx + fy) ? 5 : 4
      if (exists("wall_hatch") && wall_hatch_end[i] - first_vertex >= 2) {
        polygon = ""
        do for [v=first_vertex:wall_hatch_end[i]] {
          polygon = polygon . sprintf(" %s %.9g,%.9g", v == first_vertex ? "from" : "to", \
            wall_hatch[2*v-1], wall_hatch[2*v])
        }
        eval sprintf("set object %d polygon%s to %.9g,%.9g back fc rgb '#555555' " \
          . "fs transparent pattern %d noborder", 300 + i, polygon, \
          wall_hatch[2*first_vertex-1], wall_hatch[2*first_vertex], pattern)
      }
    }
  }
  do for [layer=1:2] {
    do for [k=1:|path_kind|] {
      if (path_layer(k) == layer) { clauses = clauses . path_clause(k) . ", " }
    }
  }
  do for [k=1:|path_kind|] {
    clauses = clauses . sprintf("keyentry with lines %s title path_key[%d], ", path_look(k), k)
  }
  if (exists("workspace_key")) {
    do for [i=1:|workspace_key|] {
      clauses = clauses . sprintf("keyentry with lines %s title workspace_key[%d], ", workspace_look, i)
    }
  }
  if (exists("wall_key")) {
    do for [i=1:|wall_key|] {
      clauses = clauses . sprintf("keyentry with lines %s title wall_key[%d], ", wall_look, i)
    }
  }
  # The key under the panel's x label, off the data.
  set key at screen xy_l - 20.0 / canvas_w, screen box_t - xy_h - 70.0 / canvas_h top left vertical \
    reverse Left maxrows 12 nobox noopaque samplen 3 width 1 font ',10.5'
  if (npanels == 0) {
    set label 99 figure_note at screen 0.995,0.008 right noenhanced font ',8' tc rgb '#888888'
  }
  eval "plot " . clauses[1:strlen(clauses) - 2]
}
unset multiplot
set output
