//! The SSL rules per game state natively (runtime/game/rules.py): the zones a robot of ours may not enter,
//! `obey` (a command made to keep them), `legal_point` and `keep_out`, with Python's float operations in
//! Python's order so that the results are bit-identical.

/// m/s: the league's limit under STOP.
pub const STOP_SPEED: f64 = 1.5;
/// m/s: what obey() caps at.
pub const OBEY_SPEED: f64 = 1.35;
/// m from the ball: STOP, the opponent's free kick and ball placement.
pub const BALL_DISTANCE: f64 = 0.5;
/// m from the opponent's defense area: STOP, ball placement, our free kick.
pub const DEFENSE_AREA_DISTANCE: f64 = 0.2;
/// m behind the ball for everyone but the penalty kicker.
pub const PENALTY_BEHIND: f64 = 1.0;
/// m from the line between ball and target at the other team's placement.
pub const PLACEMENT_CORRIDOR: f64 = 0.5;
/// m: a robot whose body is this near the ball touches it.
pub const TOUCH_MARGIN: f64 = 0.005;
pub const ROBOT_RADIUS: f64 = 0.09;
pub const BALL_RADIUS: f64 = 0.0215;
/// m: how far inside the legal side obey() keeps a robot's edge.
pub const MARGIN: f64 = 0.1;
/// m/s: how fast obey() moves a robot out of a zone it is in.
pub const PUSH_SPEED: f64 = 1.0;
/// 1/s: inward speed allowed per metre of clearance left.
pub const KP_ZONE: f64 = 3.0;
/// m/s^2: the braking obey() assumes toward a zone's edge.
pub const ZONE_DECEL: f64 = 1.5;

use crate::field::{py_max, py_min, Field, Region};
use crate::game::{GameSituation, GameState};
use crate::picture::{Action, Picture};
use crate::pymath::hypot;

/// The rule a zone keeps (`Zone.rule`; `Formation` is the skill's own keep-out disk, no rule of the game's).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    DefenseArea,
    OpponentDefenseArea,
    BallDistance,
    PlacementCorridor,
    OwnHalf,
    CentreCircle,
    BallTouched,
    PenaltyBehind,
    KeeperGoalLine,
    Formation,
}

impl Rule {
    /// The rule's name as rules.py spells it.
    pub fn name(self) -> &'static str {
        match self {
            Rule::DefenseArea => "defense_area",
            Rule::OpponentDefenseArea => "opponent_defense_area",
            Rule::BallDistance => "ball_distance",
            Rule::PlacementCorridor => "placement_corridor",
            Rule::OwnHalf => "own_half",
            Rule::CentreCircle => "centre_circle",
            Rule::BallTouched => "ball_touched",
            Rule::PenaltyBehind => "penalty_behind",
            Rule::KeeperGoalLine => "keeper_goal_line",
            Rule::Formation => "formation",
        }
    }
}

/// `Zone.kind`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Disk,
    Capsule,
    Box,
    XMax,
    XMin,
}

/// `rules.Zone`: where a robot may not be (the same fields, the same meaning).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Zone {
    pub rule: Rule,
    pub kind: Kind,
    pub a: f64,
    pub b: f64,
    pub c: f64,
    pub d: f64,
    pub e: f64,
    pub vx: f64,
    pub vy: f64,
}

const ZONE0: Zone = Zone {
    rule: Rule::DefenseArea,
    kind: Kind::XMax,
    a: 0.0,
    b: 0.0,
    c: 0.0,
    d: 0.0,
    e: 0.0,
    vx: 0.0,
    vy: 0.0,
};

impl Zone {
    #[allow(clippy::too_many_arguments)]
    pub fn new(rule: Rule, kind: Kind, a: f64, b: f64, c: f64, d: f64, e: f64, vx: f64, vy: f64) -> Zone {
        Zone {
            rule,
            kind,
            a,
            b,
            c,
            d,
            e,
            vx,
            vy,
        }
    }

    /// `Zone.clearance`: (how far the robot's edge is on the legal side, negative inside; the way out).
    pub fn clearance(&self, x: f64, y: f64, radius: f64) -> (f64, f64, f64) {
        match self.kind {
            Kind::Disk => {
                let (dx, dy) = (x - self.a, y - self.b);
                let n = hypot(dx, dy);
                if n < 1e-9 {
                    return (-self.c - radius, -1.0, 0.0);
                }
                (n - self.c - radius, dx / n, dy / n)
            }
            Kind::Capsule => {
                let (sx, sy) = (self.c - self.a, self.d - self.b);
                let n2 = sx * sx + sy * sy;
                let u = if n2 < 1e-12 {
                    0.0
                } else {
                    py_max(0.0, py_min(1.0, ((x - self.a) * sx + (y - self.b) * sy) / n2))
                };
                let (dx, dy) = (x - (self.a + u * sx), y - (self.b + u * sy));
                let n = hypot(dx, dy);
                if n < 1e-9 {
                    let mut m = n2.sqrt();
                    if m == 0.0 {
                        m = 1.0;
                    }
                    return (-self.e - radius, -sy / m, sx / m);
                }
                (n - self.e - radius, dx / n, dy / n)
            }
            Kind::Box => {
                let (x0, y0, x1, y1) = (self.a, self.b, self.c, self.d);
                if x0 <= x && x <= x1 && y0 <= y && y <= y1 {
                    let (depth, nx, ny) = box_sides(x, y, x0, y0, x1, y1)[0];
                    return (-depth - radius, nx, ny);
                }
                let (dx, dy) = (x - py_max(x0, py_min(x1, x)), y - py_max(y0, py_min(y1, y)));
                let n = hypot(dx, dy);
                (n - radius, dx / n, dy / n)
            }
            Kind::XMax => (self.a - x, -1.0, 0.0),
            Kind::XMin => (x - self.a, 1.0, 0.0),
        }
    }

    /// `Zone.exits`: a box's ways out for a robot inside it, nearest first; otherwise the one of `clearance`.
    /// Returns the ways and how many there are.
    pub fn exits(&self, x: f64, y: f64, radius: f64) -> ([(f64, f64, f64); 4], usize) {
        if self.kind == Kind::Box && self.a <= x && x <= self.c && self.b <= y && y <= self.d {
            let mut s = box_sides(x, y, self.a, self.b, self.c, self.d);
            for w in s.iter_mut() {
                w.0 = -w.0 - radius;
            }
            return (s, 4);
        }
        ([self.clearance(x, y, radius); 4], 1)
    }
}

/// A way out of a zone: (clearance, direction x, direction y).
type Way = (f64, f64, f64);

/// Python's tuple order of (depth, nx, ny) (`<` on tuples of floats, element by element).
fn tuple_lt(p: &(f64, f64, f64), q: &(f64, f64, f64)) -> bool {
    if p.0 != q.0 {
        return p.0 < q.0;
    }
    if p.1 != q.1 {
        return p.1 < q.1;
    }
    p.2 < q.2
}

/// The four sides of a box (depth, direction out), sorted as Python's `sorted` (stable, by tuple order).
fn box_sides(x: f64, y: f64, x0: f64, y0: f64, x1: f64, y1: f64) -> [(f64, f64, f64); 4] {
    let mut s = [
        (x - x0, -1.0, 0.0),
        (x1 - x, 1.0, 0.0),
        (y - y0, 0.0, -1.0),
        (y1 - y, 0.0, 1.0),
    ];
    // insertion sort: stable, and only `<` between elements, as Python's sort
    for i in 1..4 {
        let mut j = i;
        while j > 0 && tuple_lt(&s[j], &s[j - 1]) {
            s.swap(j, j - 1);
            j -= 1;
        }
    }
    s
}

/// The zones of one robot: at most 9 (a fixed array, no allocation on the hot path).
#[derive(Clone, Copy, Debug)]
pub struct Zones {
    pub n: usize,
    pub z: [Zone; 10],
}

impl Zones {
    fn push(&mut self, z: Zone) {
        self.z[self.n] = z;
        self.n += 1;
    }

    pub fn as_slice(&self) -> &[Zone] {
        &self.z[..self.n]
    }
}

/// `rules.kicker_of`: our kicker at our restart (placer at our placement): our robot nearest to the ball (ties:
/// lower shirt number) other than the goalkeeper; an index into the picture's robots.
pub fn kicker_of(sit: &GameSituation, pic: &Picture, team: u8, keeper: Option<i64>) -> Option<usize> {
    let keep = sit.keeper_id(keeper);
    if !sit.state.kicker() && sit.state != GameState::BallPlacementUs {
        return None;
    }
    let b = &pic.ball;
    let mut best: Option<(f64, u8)> = None;
    let mut who = None;
    for (i, r) in pic.robots.iter().enumerate() {
        if r.team != team || Some(r.id as i64) == keep {
            continue;
        }
        let key = (hypot(r.x - b.x, r.y - b.y), r.id);
        let less = match best {
            None => true,
            // Python's tuple order: the first items that differ decide
            Some((d, id)) => {
                if key.0 != d {
                    key.0 < d
                } else {
                    key.1 < id
                }
            }
        };
        if less {
            best = Some(key);
            who = Some(i);
        }
    }
    who
}

fn box_zone(rule: Rule, region: &Region, margin: f64) -> Zone {
    let (x0, y0, x1, y1) = match *region {
        Region::Rect { x0, y0, x1, y1, .. } => (x0, y0, x1, y1),
        Region::Segment { x0, y0, x1, y1 } => (x0, y0, x1, y1),
        Region::Circle { .. } => (0.0, 0.0, 0.0, 0.0),
    };
    Zone::new(
        rule,
        Kind::Box,
        x0 - margin,
        y0 - margin,
        x1 + margin,
        y1 + margin,
        0.0,
        0.0,
        0.0,
    )
}

/// Region indices in `field::REGION_NAMES`.
const OWN_DEFENSE: usize = 7;
const OPP_DEFENSE: usize = 8;

/// `rules.zones`: the places robot `me` (ours; an index into the picture) may not be; empty in open play.
/// `kicker`: None computes it (`kicker_of`) as Python's default does.
pub fn zones(
    sit: &GameSituation,
    pic: &Picture,
    field: &Field,
    me: usize,
    keeper: Option<i64>,
    kicker: Option<usize>,
    radius: f64,
) -> Zones {
    use GameState::*;
    let mut out = Zones { n: 0, z: [ZONE0; 10] };
    let st = sit.state;
    if st == Running || st == Halt {
        return out;
    }
    let b = &pic.ball;
    let hl = field.half_length();
    let keep = sit.keeper_id(keeper);
    let r = &pic.robots[me];
    let is_keeper = keep.is_some() && Some(r.id as i64) == keep;
    let mut kicker = kicker;
    if (st.kicker() || st == BallPlacementUs) && kicker.is_none() {
        kicker = kicker_of(sit, pic, r.team, keep);
    }
    let is_kicker = kicker == Some(me);
    let placer = is_kicker && st == BallPlacementUs;
    let in_play = sit.ball_in_play;
    if !is_keeper && !placer && !matches!(st, TimeoutUs | TimeoutThem | Break | PostGame) {
        out.push(box_zone(Rule::DefenseArea, &field.regions[OWN_DEFENSE], 0.0));
    }
    if !placer && matches!(st, Stop | BallPlacementUs | BallPlacementThem | DirectFreeUs) {
        out.push(box_zone(
            Rule::OpponentDefenseArea,
            &field.regions[OPP_DEFENSE],
            DEFENSE_AREA_DISTANCE,
        ));
    }
    if matches!(st, Stop | DirectFreeThem | BallPlacementThem) {
        out.push(Zone::new(
            Rule::BallDistance,
            Kind::Disk,
            b.x,
            b.y,
            BALL_DISTANCE,
            0.0,
            0.0,
            b.vx,
            b.vy,
        ));
    }
    if st == BallPlacementThem {
        if let Some((tx, ty)) = sit.placement_target {
            out.push(Zone::new(
                Rule::PlacementCorridor,
                Kind::Capsule,
                b.x,
                b.y,
                tx,
                ty,
                PLACEMENT_CORRIDOR,
                b.vx,
                b.vy,
            ));
        }
    }
    if matches!(st, PrepareKickoffUs | PrepareKickoffThem | KickoffThem) || (st == KickoffUs && !is_kicker && !in_play)
    {
        out.push(Zone::new(
            Rule::OwnHalf,
            Kind::XMax,
            -radius,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ));
    }
    if matches!(st, PrepareKickoffThem | KickoffThem) && !in_play {
        out.push(Zone::new(
            Rule::CentreCircle,
            Kind::Disk,
            0.0,
            0.0,
            field.center_radius,
            0.0,
            0.0,
            0.0,
            0.0,
        ));
    }
    if matches!(st, PrepareKickoffUs | PreparePenaltyUs | PreparePenaltyThem) || (st == PenaltyThem && !in_play) {
        out.push(Zone::new(
            Rule::BallTouched,
            Kind::Disk,
            b.x,
            b.y,
            BALL_RADIUS + TOUCH_MARGIN,
            0.0,
            0.0,
            b.vx,
            b.vy,
        ));
    }
    if matches!(st, PreparePenaltyUs | PenaltyUs) && !is_kicker && !in_play {
        out.push(Zone::new(
            Rule::PenaltyBehind,
            Kind::XMax,
            b.x - PENALTY_BEHIND - radius,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
            0.0,
        ));
    }
    if matches!(st, PreparePenaltyThem | PenaltyThem) && !in_play {
        if is_keeper {
            out.push(Zone::new(
                Rule::KeeperGoalLine,
                Kind::XMax,
                -hl + radius - 0.01,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ));
        } else {
            out.push(Zone::new(
                Rule::PenaltyBehind,
                Kind::XMin,
                b.x + PENALTY_BEHIND + radius,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ));
        }
    }
    out
}

/// `rules.obey`: `action` for robot `me` made to keep the situation's rules (HALT stops; kicks only where
/// allowed; no velocity into a zone, out of one it is in; the speed capped under STOP). `action` itself when
/// nothing changes.
#[allow(clippy::too_many_arguments)]
pub fn obey(
    sit: &GameSituation,
    pic: &Picture,
    field: &Field,
    me: usize,
    action: Action,
    keeper: Option<i64>,
    kicker: Option<usize>,
    radius: f64,
    margin: f64,
) -> Action {
    let st = sit.state;
    if st == GameState::Running {
        return action;
    }
    if st == GameState::Halt {
        return Action {
            vx: 0.0,
            vy: 0.0,
            w: 0.0,
            robot_frame: false,
            kick_speed: 0.0,
            chip: false,
            dribbler: false,
        };
    }
    let r = &pic.robots[me];
    let (mut vx, mut vy) = (action.vx, action.vy);
    let (w, mut kick, mut chip, drib) = (action.w, action.kick_speed, action.chip, action.dribbler);
    if action.robot_frame {
        let (c, s) = (r.theta.cos(), r.theta.sin());
        let (ax, ay) = (c * vx - s * vy, s * vx + c * vy);
        vx = ax;
        vy = ay;
    }
    let (mut fx, mut fy) = (vx, vy);
    let mut bounds: [(f64, f64, f64); 10] = [(0.0, 0.0, 0.0); 10];
    let mut nb = 0usize;
    let mut boxed: [(usize, [Way; 4]); 10] = [(0, [(0.0, 0.0, 0.0); 4]); 10];
    let mut nboxed = 0usize;
    let zs = zones(sit, pic, field, me, keeper, kicker, radius);
    for z in zs.as_slice() {
        let (ways, nways) = z.exits(r.x, r.y, radius);
        let (mut clear, nx, ny) = ways[0];
        clear -= margin;
        let mut least;
        if clear < 0.0 {
            least = py_min(PUSH_SPEED, 0.2 + KP_ZONE * -clear);
            if nways > 1 {
                boxed[nboxed] = (nb, ways);
                nboxed += 1;
            }
        } else {
            least = -py_min(KP_ZONE * clear, (2.0 * ZONE_DECEL * clear).sqrt());
            if least < -4.0 {
                continue;
            }
        }
        least += z.vx * nx + z.vy * ny;
        bounds[nb] = (least, nx, ny);
        nb += 1;
    }
    for &(i, ways) in boxed[..nboxed].iter() {
        let least = bounds[i].0;
        for &(_clear, nx, ny) in ways.iter() {
            let ok = bounds[..nb]
                .iter()
                .enumerate()
                .all(|(j, b)| j == i || b.0 < -0.3 || nx * b.1 + ny * b.2 > -0.3);
            if ok {
                bounds[i] = (least, nx, ny);
                break;
            }
        }
    }
    let passes = if nb > 1 { 4 } else { 1 };
    for _ in 0..passes {
        let mut moved = false;
        for &(least, nx, ny) in bounds[..nb].iter() {
            let vn = fx * nx + fy * ny;
            if vn < least - 1e-9 {
                let (ax, ay) = (fx + (least - vn) * nx, fy + (least - vn) * ny);
                fx = ax;
                fy = ay;
                moved = true;
            }
        }
        if !moved {
            break;
        }
    }
    if st == GameState::Stop || st == GameState::BallPlacementThem {
        let sp = hypot(fx, fy);
        if sp > OBEY_SPEED {
            let (ax, ay) = (fx * OBEY_SPEED / sp, fy * OBEY_SPEED / sp);
            fx = ax;
            fy = ay;
        }
    }
    if kick > 0.0 && !sit.may_kick() {
        kick = 0.0;
        chip = false;
    }
    if fx == vx && fy == vy && kick == action.kick_speed {
        return action;
    }
    if action.robot_frame {
        let (c, s) = (r.theta.cos(), r.theta.sin());
        let (ax, ay) = (c * fx + s * fy, -s * fx + c * fy);
        fx = ax;
        fy = ay;
    }
    Action {
        vx: fx,
        vy: fy,
        w,
        robot_frame: action.robot_frame,
        kick_speed: kick,
        chip,
        dribbler: drib,
    }
}

/// `rules.keep_out`: a field-frame velocity bounded as obey() bounds it for one zone.
pub fn keep_out(zone: &Zone, x: f64, y: f64, vx: f64, vy: f64, radius: f64, margin: f64) -> (f64, f64) {
    let (mut clear, nx, ny) = zone.clearance(x, y, radius);
    clear -= margin;
    let mut least = if clear < 0.0 {
        py_min(PUSH_SPEED, 0.2 + KP_ZONE * -clear)
    } else {
        -py_min(KP_ZONE * clear, (2.0 * ZONE_DECEL * clear).sqrt())
    };
    least += zone.vx * nx + zone.vy * ny;
    let vn = vx * nx + vy * ny;
    if vn < least {
        return (vx + (least - vn) * nx, vy + (least - vn) * ny);
    }
    (vx, vy)
}

/// `rules.legal_point`: the point nearest to `point` (a few projections) where robot `me` keeps the rules with
/// `margin` to spare, inside the field; `point` itself in open play or when it is legal.
#[allow(clippy::too_many_arguments)]
pub fn legal_point(
    sit: &GameSituation,
    pic: &Picture,
    field: &Field,
    me: usize,
    point: (f64, f64),
    keeper: Option<i64>,
    kicker: Option<usize>,
    radius: f64,
    margin: f64,
) -> (f64, f64) {
    if sit.state == GameState::Running || sit.state == GameState::Halt {
        return point;
    }
    let zs = zones(sit, pic, field, me, keeper, kicker, radius);
    if zs.n == 0 {
        return point;
    }
    let (mut x, mut y) = point;
    let lx = field.half_length() + field.margin_goal - radius - 0.02;
    let ly = field.half_width() + field.margin_touch - radius - 0.02;
    for _ in 0..6 {
        let mut moved = false;
        for z in zs.as_slice() {
            let (clear, nx, ny) = z.clearance(x, y, radius);
            if clear < margin - 1e-9 {
                let step = margin - clear + 1e-3;
                let (ax, ay) = (x + nx * step, y + ny * step);
                x = ax;
                y = ay;
                moved = true;
            }
        }
        x = py_max(-lx, py_min(lx, x));
        y = py_max(-ly, py_min(ly, y));
        if !moved {
            break;
        }
    }
    (x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_sides_sort_as_python_tuples() {
        // x - x0 == y1 - y: equal depths, then the direction decides ((0.5, -1.0, 0.0) < (0.5, 0.0, 1.0))
        let s = box_sides(0.5, 0.5, 0.0, -1.0, 2.0, 1.0);
        assert_eq!(s[0], (0.5, -1.0, 0.0));
        assert_eq!(s[1], (0.5, 0.0, 1.0));
        assert_eq!(s[2], (1.5, 0.0, -1.0));
        assert_eq!(s[3], (1.5, 1.0, 0.0));
    }

    #[test]
    fn zones_are_empty_in_open_play_and_halt() {
        let pic = Picture {
            t: 0.0,
            ball: Default::default(),
            robots: vec![Default::default()],
        };
        let field = Field::division_b();
        for st in [GameState::Running, GameState::Halt] {
            let sit = GameSituation {
                state: st,
                ..Default::default()
            };
            assert_eq!(zones(&sit, &pic, &field, 0, None, None, ROBOT_RADIUS).n, 0);
        }
        let stop = GameSituation {
            state: GameState::Stop,
            ..Default::default()
        };
        let z = zones(&stop, &pic, &field, 0, None, None, ROBOT_RADIUS);
        let rules: Vec<&str> = z.as_slice().iter().map(|z| z.rule.name()).collect();
        assert_eq!(rules, ["defense_area", "opponent_defense_area", "ball_distance"]);
    }

    #[test]
    fn halt_stops_in_the_field_frame() {
        let pic = Picture {
            t: 0.0,
            ball: Default::default(),
            robots: vec![Default::default()],
        };
        let sit = GameSituation {
            state: GameState::Halt,
            ..Default::default()
        };
        let a = Action {
            vx: 1.0,
            vy: 2.0,
            w: 3.0,
            robot_frame: true,
            kick_speed: 4.0,
            chip: true,
            dribbler: true,
        };
        let b = obey(&sit, &pic, &Field::division_b(), 0, a, None, None, ROBOT_RADIUS, MARGIN);
        assert_eq!(
            (b.vx, b.vy, b.w, b.robot_frame, b.kick_speed, b.dribbler),
            (0.0, 0.0, 0.0, false, 0.0, false)
        );
    }
}
