// The game: a world, players that stand still, and brush entities that stay where the map puts
// them (solid, as the compiled level has them). Probes (probes.qc, written by the test) run on
// the first frame and then quit.

void() probes;
// 1 when the test renders a frame in the client (game.qc says), 0 for the dedicated probes.
float() rendering;
float probed;
float frames;

void() main = {};
void() worldspawn = { precache_model("progs/player.mdl"); };
void() StartFrame = {
    if (rendering()) {
        return;
    }
    if (!probed) {
        probed = 1;
        probes();
        dprint("PROBES END\n");
        localcmd("quit\n");
    }
};
void() PlayerPreThink = {};
// The rendered test: a screenshot once the view has settled, then quit.
void() PlayerPostThink = {
    if (!rendering()) {
        return;
    }
    frames = frames + 1;
    if (frames == 40) {
        stuffcmd(self, "screenshot\n");
    }
    if (frames == 80) {
        localcmd("quit\n");
    }
};
void() ClientKill = {};
void() ClientConnect = {};
// The player stands still at the map's start, the eye 22 units above its origin (as the
// engine's view_ofs puts it, and as `vischeck render --camera start` places the camera).
void() PutClientInServer = {
    local entity spot;
    spot = find(world, classname, "info_player_start");
    self.classname = "player";
    self.movetype = MOVETYPE_NONE;
    self.solid = SOLID_NOT;
    setmodel(self, "progs/player.mdl");
    setsize(self, '-16 -16 -24', '16 16 32');
    if (spot) {
        setorigin(self, spot.origin);
        self.angles = spot.angles;
    }
    self.v_angle = self.angles;
    self.fixangle = 1;
    self.view_ofs = '0 0 22';
    // Alive: the client rolls a dead player's view.
    self.health = 100;
};
// Where the player starts: kept for PutClientInServer.
void() info_player_start = {};
void() ClientDisconnect = {};
void() SetNewParms = {};
void() SetChangeParms = {};

// A brush entity kept solid where the map puts it.
void() solid_model = {
    if (!self.model) { remove(self); return; }
    self.solid = SOLID_BSP;
    self.movetype = MOVETYPE_PUSH;
    setmodel(self, self.model);
};
// A brush entity that is drawn and not solid.
void() drawn_model = {
    if (!self.model) { remove(self); return; }
    self.solid = SOLID_NOT;
    setmodel(self, self.model);
};

// Probes: each prints one line.
void(float i, vector p) probe_contents = {
    dprint("P "); dprint(ftos(i)); dprint(" "); dprint(ftos(pointcontents(p))); dprint("\n");
};
void(float i, vector a, vector b) probe_line = {
    local entity e;
    // Not `world` as the entity to ignore: every entity's owner is the world, and the engine
    // does not clip a trace against what its ignored entity owns.
    e = spawn();
    traceline(a, b, 1, e);
    remove(e);
    // ftos prints one decimal: fixed point, 2^20 a unit (fractions) and 1/1000 (normals).
    dprint("T "); dprint(ftos(i)); dprint(" "); dprint(ftos(floor(trace_fraction * 1048576 + 0.5)));
    dprint(" "); dprint(ftos(trace_startsolid));
    dprint(" "); dprint(ftos(floor(trace_plane_normal_x * 1000 + 0.5)));
    dprint(" "); dprint(ftos(floor(trace_plane_normal_y * 1000 + 0.5)));
    dprint(" "); dprint(ftos(floor(trace_plane_normal_z * 1000 + 0.5))); dprint("\n");
};
// Hull 1: the player's box dropped 256 units (the engine's droptofloor, which moves by the box's
// hull: vanilla Quake has no tracebox builtin).
void(float i, vector p) probe_drop = {
    local entity e, s;
    e = spawn();
    setsize(e, '-16 -16 -24', '16 16 32');
    setorigin(e, p);
    s = self;
    self = e;
    if (droptofloor()) {
        dprint("D "); dprint(ftos(i)); dprint(" 1 "); dprint(ftos(floor(e.origin_z * 64 + 0.5))); dprint("\n");
    } else {
        dprint("D "); dprint(ftos(i)); dprint(" 0 0\n");
    }
    self = s;
    remove(e);
};
