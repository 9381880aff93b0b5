mod common;
use traco_sumo::traci::*;

#[tokio::test]
async fn smoke() {
    let sc = common::Scenario::new(200.0, 3, "");
    let mut c = sc.launch(&[]).await;
    println!("{:?}", c.version());
    c.vehicle_add(
        "v0",
        &VehicleSpec {
            type_id: "car".into(),
            ..VehicleSpec::on_route("r0")
        },
    )
    .await
    .unwrap();
    let mut b = Batch::new();
    b.subscribe(Domain::Vehicle, "v0", &[0x40, 0x42]);
    b.simulation_subscribe(&[simulation::DEPARTED_IDS.id]);
    b.simulation_step();
    c.execute(&mut b).await.unwrap().check().unwrap();
    b.clear();
    b.subscribe(Domain::Vehicle, "v0", &[0x40, 0x42]);
    b.simulation_step();
    c.execute(&mut b).await.unwrap().check().unwrap();
    println!("{:?}", c.subscriptions().get(vehicle::SPEED, "v0"));
    println!("{:?}", c.subscriptions().get(vehicle::POSITION, "v0"));
    println!("{:?}", c.vehicle_position("v0").await);
    println!("{:?}", c.vehicle_speed("nope").await);
    c.close().await.unwrap();
}
