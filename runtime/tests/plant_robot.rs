//! The Pushbot command set at the robot boundary: parsing and the simulated robot's replies.

use snn_runtime::PlantConfig;
use snn_runtime::{
    Robot, RobotCommand, RobotError, RobotReply, SimPushbot, parse_command, parse_reply,
};

#[test]
fn parses_the_command_set() {
    assert_eq!(parse_command("!M+"), Ok(RobotCommand::EnableMotors(true)));
    assert_eq!(
        parse_command("!M-\r\n"),
        Ok(RobotCommand::EnableMotors(false))
    );
    assert_eq!(
        parse_command("!MV0=42"),
        Ok(RobotCommand::Velocity {
            motor: 0,
            value: 42
        })
    );
    assert_eq!(
        parse_command("!MV1=-250"),
        Ok(RobotCommand::Velocity {
            motor: 1,
            value: -100
        }),
        "clipped to the firmware range"
    );
    assert_eq!(
        parse_command("!S+128,5"),
        Ok(RobotCommand::StreamOn {
            mask: 128,
            period_ms: 5
        })
    );
    assert_eq!(parse_command("!S-"), Ok(RobotCommand::StreamOff));
    assert_eq!(
        parse_reply("-S7 -3 12 1012"),
        Ok(RobotReply::Gyro([-3, 12, 1012]))
    );
}

fn column(e: RobotError) -> (usize, String) {
    match e {
        RobotError::Malformed { column, reason, .. } => (column, reason),
        other => panic!("expected Malformed, got {other:?}"),
    }
}

#[test]
fn malformed_lines_say_where() {
    assert_eq!(column(parse_command("MV0=3").unwrap_err()).0, 1);
    let (c, r) = column(parse_command("!MV0=fast").unwrap_err());
    assert_eq!(c, 6);
    assert!(r.contains("integer velocity"), "{r}");
    assert_eq!(column(parse_command("!MV2=3").unwrap_err()).0, 4);
    assert!(column(parse_command("!S+128").unwrap_err()).1.contains('`'));
    assert_eq!(column(parse_command("!S+128,0").unwrap_err()).0, 8);
    assert!(matches!(
        parse_command("!D+"),
        Err(RobotError::Unsupported(_))
    ));
    let (c, r) = column(parse_reply("-S7 1 x 3").unwrap_err());
    assert_eq!((c, r.as_str()), (7, "`x` is not an integer"));
    assert!(
        column(parse_reply("-S7 1 2").unwrap_err())
            .1
            .contains("found 2")
    );
    assert!(
        column(parse_reply("-S7 1 2 3 4").unwrap_err())
            .1
            .contains("more than 3")
    );
    assert_eq!(column(parse_reply("-S8 1 2 3").unwrap_err()).0, 1);
}

#[test]
fn sim_pushbot_streams_gyro_lines_and_obeys_commands() {
    let cfg = PlantConfig {
        noise_add: 0.0,
        noise_speed: 0.0,
        ..PlantConfig::default()
    };
    let mut bot = SimPushbot::new(&cfg, 1).unwrap();
    // Not streaming yet: no lines.
    assert!(bot.poll(20_000).unwrap().is_empty());
    bot.send("!S+128,5").unwrap();
    bot.send("!MV0=30").unwrap();
    // Motors disabled: the velocity is remembered but has no effect.
    let lines = bot.poll(500_000).unwrap();
    assert_eq!(lines.len(), 96, "(500 - 20) ms at 200 Hz");
    assert_eq!(lines[0], (25_000, "-S7 0 0 0".to_string()));
    bot.send("!M+").unwrap();
    let lines = bot.poll(3_500_000).unwrap();
    let last = parse_reply(&lines.last().unwrap().1).unwrap();
    assert_eq!(last, RobotReply::Gyro([0, 0, 1000]));
    assert!(lines.windows(2).all(|w| w[1].0 - w[0].0 == 5_000));
    // The idle track's command changes nothing; a slower stream halves the line count.
    bot.send("!MV1=100").unwrap();
    bot.send("!S+128,10").unwrap();
    assert_eq!(bot.poll(4_500_000).unwrap().len(), 100);
    assert_eq!(bot.plant().motor_command(), 30);
    bot.send("!M-").unwrap();
    bot.poll(4_600_000).unwrap();
    assert_eq!(bot.plant().motor_command(), 0);
    assert!(bot.send("!S+256,5").is_err(), "only the gyro is simulated");
    assert!(bot.send("garbage").is_err());
}
