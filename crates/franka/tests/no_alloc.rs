//! No heap allocation in the loop of the virtual FR3: robot cycles with
//! commands, misses, a reflex and its recovery; and the server's whole step
//! (TCP service, UDP receive and send, the cycle) with a client connected.

use std::net::{IpAddr, Ipv4Addr};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

use impedance_fci::client::Client;
use impedance_fci::service::{
    Deviation, MoveControllerMode, MoveMotionGeneratorMode, MoveRequest, MoveStatus,
};
use impedance_fci::{Command, RobotCommand, RobotState, VERSION};
use impedance_franka::{Clock, FlexiblePlant, Server, ServerConfig, VirtualRobot};

fn robot_file() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../robots/fr3/fr3.toml")
}

fn torque_move() -> MoveRequest {
    let d = Deviation {
        translation: 0.0,
        rotation: 0.0,
        elbow: 0.0,
    };
    MoveRequest {
        controller_mode: MoveControllerMode::ExternalController,
        motion_generator_mode: MoveMotionGeneratorMode::None,
        maximum_path_deviation: d,
        maximum_goal_pose_deviation: d,
        use_async_motion_generator: false,
        maximum_velocity: [0.0; 7],
    }
}

#[test]
fn robot_cycles_do_not_allocate() {
    let seen = allocation_counter::measure(|| {
        std::hint::black_box(vec![1u8; 16]);
    });
    assert_eq!(seen.count_total, 1, "the counter sees allocations");
    let mut r = VirtualRobot::new(FlexiblePlant::load(&robot_file()).expect("loads"));
    let mut st = RobotState::new();
    let mut buf = [0u8; RobotState::SIZE];
    assert_eq!(r.start_move(1, &torque_move()), MoveStatus::MotionStarted);
    let info = allocation_counter::measure(|| {
        for k in 0..2000u64 {
            let mut c = RobotCommand::ZERO;
            c.message_id = r.message_id();
            c.control.tau_j_d[0] = 0.5 * ((k as f64) * 0.01).sin();
            if k == 1500 {
                c.control.tau_j_d[1] = f64::NAN;
            }
            if k == 1600 {
                r.recover();
                r.start_move(2, &torque_move());
            }
            r.cycle(if k % 7 == 0 { None } else { Some(&c) });
            std::hint::black_box(r.take_move_response());
            r.fill_state(&mut st);
            st.encode(&mut buf);
        }
    });
    assert!(r.counters().reflexes >= 1, "the reflex path ran");
    assert_eq!(info.count_total, 0);
}

#[test]
fn server_steps_do_not_allocate() {
    let host = IpAddr::V4(Ipv4Addr::new(127, 0, 0, 41));
    let mut config = ServerConfig::new(robot_file());
    config.bind = host;
    // Lockstep: the server waits for each command, so a loaded machine
    // cannot starve the client into a communication reflex.
    config.clock = Clock::Lockstep;
    config.patience = Duration::from_secs(2);
    let mut server = Server::bind(config).expect("binds");
    let done = Arc::new(AtomicBool::new(false));
    let flag = done.clone();
    let client = std::thread::spawn(move || {
        let mut c = Client::connect(host, VERSION, Duration::from_secs(2)).expect("connects");
        let (_, urdf) = c.robot_model().expect("model");
        assert!(urdf.contains("position_based_velocity_limits"));
        c.recv_state().expect("state");
        let id = c.send(Command::Move, &torque_move()).expect("move");
        let first: MoveStatus = c.response(Command::Move, id).expect("started");
        assert_eq!(first, MoveStatus::MotionStarted);
        let mut moving = 0;
        while moving < 1500 {
            let s = c.recv_state().expect("state");
            if s.robot_mode == impedance_fci::RobotMode::Move {
                moving += 1;
                let mut cmd = RobotCommand::ZERO;
                cmd.message_id = s.message_id;
                cmd.control.torque_command_finished = moving == 1500;
                c.send_command(&cmd).expect("command");
            }
        }
        let end: MoveStatus = c.response(Command::Move, id).expect("end");
        flag.store(true, Ordering::SeqCst);
        end
    });
    // Connection, model and motion start outside the measurement.
    for _ in 0..300 {
        server.step();
    }
    assert!(server.robot().moving(), "the motion runs");
    let info = allocation_counter::measure(|| {
        for _ in 0..1000 {
            server.step();
        }
    });
    let mut n = 0;
    while !done.load(Ordering::SeqCst) && n < 5000 {
        server.step();
        n += 1;
    }
    assert_eq!(client.join().expect("client"), MoveStatus::Success);
    let c = server.robot().counters();
    assert!(c.commands_received > 900, "{c:?}");
    assert_eq!(info.count_total, 0);
}

#[test]
fn client_loop_steps_do_not_allocate() {
    use impedance_control::AnyFactory;
    use impedance_franka::run::{self, Flow, FrankaSettings, RunConfig, RunOptions};

    let host = IpAddr::V4(Ipv4Addr::new(127, 0, 0, 49));
    let mut config = ServerConfig::new(robot_file());
    config.bind = host;
    config.clock = Clock::Lockstep;
    config.patience = Duration::from_secs(2);
    let mut server = Server::bind(config).expect("binds");
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    let served = std::thread::spawn(move || {
        while !flag.load(Ordering::Relaxed) {
            server.step();
        }
    });
    let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    let sc =
        impedance_sim::Scenario::load(&root.join("scenarios/franka/steps.toml")).expect("scenario");
    let cfg = RunConfig {
        file: root.join("scenarios/franka/no-alloc.toml"),
        controller: sc.spec.controller.clone(),
        franka: FrankaSettings {
            robot: Some(robot_file().display().to_string()),
            ..FrankaSettings::default()
        },
    };
    let log = std::env::temp_dir().join(format!("impedance-noalloc-{}", std::process::id()));
    let opts = RunOptions {
        host,
        port: impedance_fci::COMMAND_PORT,
        config: cfg,
        scenario: Some(sc),
        duration: None,
        log_dir: Some(log.clone()),
        urdf: None,
        timeout: Duration::from_secs(5),
    };
    let mut p =
        run::prepare::<AnyFactory>(&opts, Arc::new(AtomicBool::new(false))).expect("set-up");
    p.control
        .robot
        .start_torque_control()
        .expect("torque control");
    // Set-up cycles outside the measurement.
    for _ in 0..10 {
        assert_eq!(p.control.step().expect("step"), Flow::Continue);
    }
    // 1500 cycles across the first setpoint step (0.5005 s), events,
    // logging into the ring, the command path with its limits.
    let info = allocation_counter::measure(|| {
        for _ in 0..1500 {
            std::hint::black_box(p.control.step().expect("step"));
        }
    });
    assert!(p.control.cycles() > 1400, "{} cycles", p.control.cycles());
    assert!(p.control.trajectory_time() > 0.6);
    stop.store(true, Ordering::Relaxed);
    served.join().expect("server");
    let _ = std::fs::remove_dir_all(&log);
    assert_eq!(info.count_total, 0);
}
